softdeca_add_test(NAME mpi_parallel_h5 SOURCES test_parallel_h5.cpp LIBS softdeca_mpi RANKS 2 LABELS unit)
