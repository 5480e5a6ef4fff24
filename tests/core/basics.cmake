softdeca_add_test(NAME core_mesh_io SOURCES test_mesh_io.cpp LABELS unit)
softdeca_add_cli_test(NAME cli_help ARGS --help REGEX "info")
