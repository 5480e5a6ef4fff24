# Every numeric option of softdeca fit / template / identity is range-checked before any work:
# exit 2, the message names the option and its range, nothing written. (fit --level 9 once exited
# 1: the level reached build_template unchecked.)
function(cli_range_test name regex)
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/${name}_out)
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:softdeca> "-DARGS=${ARGN};--out;${_out}"
    -DEXPECT_EXIT=2 "-DREGEX=${regex}" "-DNO_OUTPUT=${_out}" -P ${PROJECT_SOURCE_DIR}/tests/run_cli.cmake)
  set_tests_properties(${name} PROPERTIES LABELS "cli;fault;badinput" ENVIRONMENT "${SOFTDECA_MPI_ENV}" TIMEOUT 120)
endfunction()
# fit checks its options before it reads the skin (which does not exist here).
set(_skin ${CMAKE_CURRENT_BINARY_DIR}/no_such_skin.obj)
cli_range_test(cli_fit_bad_level_high "--level: got 9, expected level in 1\\.\\.6" fit --skin ${_skin} --level 9)
cli_range_test(cli_fit_bad_level_low "--level: got 0, expected level in 1\\.\\.6" fit --skin ${_skin} --level 0)
cli_range_test(cli_fit_bad_centres "--centres: got 5, expected centres in 10\\.\\.5000" fit --skin ${_skin} --centres 5)
cli_range_test(cli_fit_bad_min_thickness "--min-thickness: got 0, expected 0 < min_thickness <= 5 mm"
  fit --skin ${_skin} --min-thickness 0)
cli_range_test(cli_template_bad_skin_edge "--skin-edge: got 0.1, expected 0.5 <= skin_edge_mm <= 20 mm"
  template --skin-edge 0.1)
cli_range_test(cli_template_bad_layers_range_text "--layers: got 9, expected layers in 1\\.\\.8" template --layers 9)
cli_range_test(cli_identity_bad_level "--level: got 9, expected level in 1\\.\\.6" identity --level 9)
cli_range_test(cli_identity_bad_count "--count: got 0, expected count in 1\\.\\.10000" identity --count 0)
