# Staged output folders: commit replaces the --out folder whole, an uncommitted run leaves it
# byte-identical (unit), and a real rerun with fewer outputs leaves no stale file (CLI).
softdeca_add_test(NAME core_staged_output SOURCES test_staged_output.cpp LABELS unit)
add_test(NAME cli_rerun_replaces_output COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:softdeca>
  -DOUT=${PROJECT_BINARY_DIR}/tests/core/rerun_out -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/run_rerun.cmake)
set_tests_properties(cli_rerun_replaces_output PROPERTIES LABELS "cli;fault" ENVIRONMENT "${SOFTDECA_MPI_ENV}"
  TIMEOUT 600)
