softdeca_add_test(NAME core_mesh_io SOURCES test_mesh_io.cpp LABELS unit)
# --help lists every subcommand, in registration order (src/cli/commands.cpp), each with its help.
softdeca_add_cli_test(NAME cli_help ARGS --help
  REGEX "info +print the build configuration.*template .*identity .*fit .*blendshapes .*simulate .*sweep .*merge .*sweep-status .*train .*eval ")
