# A sample's result depends only on the sample (fresh SNES per solve, bitwise CSR fast path), and
# an exception inside a SNES callback is a failed load step, not a crash.
softdeca_add_test(NAME fem_determinism SOURCES test_determinism.cpp LIBS softdeca_fem LABELS unit verification)
softdeca_add_test(NAME fem_callback_error_mpi SOURCES test_callback_error_mpi.cpp LIBS softdeca_fem LABELS unit fault
  RANKS 2 TIMEOUT 120)
