# One validity rule for every scene kind (fem/scene.hpp state_is_valid): a converged state with
# an inverted tet is not valid -> exit 1, outputs written, summary.json says valid = false and why.
set(_out ${PROJECT_BINARY_DIR}/tests/fem/validity_out/squash)
add_test(NAME fem_cli_simulate_inverted_is_invalid COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:softdeca>
  "-DARGS=simulate;${CMAKE_CURRENT_LIST_DIR}/data/squash_inverts.toml;--out;${_out}" -DEXPECT_EXIT=1
  "-DREGEX=converged, but NOT valid \\([0-9]+ inverted tets"
  -DSUMMARY=${_out}/summary.json "-DFRESH=${_out}"
  "-DSUMMARY_CHECKS=converged=true;valid=false;inverted_tets>0"
  -P ${PROJECT_SOURCE_DIR}/tests/run_cli.cmake)
set_tests_properties(fem_cli_simulate_inverted_is_invalid PROPERTIES LABELS "cli;verification"
  ENVIRONMENT "${SOFTDECA_MPI_ENV}" TIMEOUT 300)
