softdeca_add_test(NAME fem_solver SOURCES test_solver.cpp LIBS softdeca_fem LABELS unit verification)
