softdeca_add_test(NAME fem_mesh_io SOURCES test_mesh_io.cpp LIBS softdeca_fem LABELS unit)
softdeca_add_test(NAME fem_parallel SOURCES test_parallel.cpp LIBS softdeca_fem LABELS unit verification RANKS 2)
