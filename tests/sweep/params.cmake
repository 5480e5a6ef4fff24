# Declared parameters (fem/parameters.hpp, sweep::spec_parameters): the table's defaults and
# ranges, the same rejection in scenes and specs (unit); effect names checked at parse time (CLI).
softdeca_add_test(NAME sweep_parameters SOURCES test_parameters.cpp LIBS softdeca_sweep LABELS unit)

# sweep.cmake (included after this file) defines sweep_cli_test; the same pattern here: the real
# program, exit 2, nothing written, the message naming the field and what is expected.
function(params_cli_test)
  cmake_parse_arguments(T "" "NAME;EXIT;REGEX;OUT" "ARGS" ${ARGN})
  set(_exe softdeca)  # softdeca_sweep_tools and SOFTDECA_SWEEP_FEM are gone: softdeca always has the FEM
  add_test(NAME ${T_NAME} COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:${_exe}> "-DARGS=${T_ARGS}"
    -DEXPECT_EXIT=${T_EXIT} "-DREGEX=${T_REGEX}" "-DNO_OUTPUT=${T_OUT}" -P ${PROJECT_SOURCE_DIR}/tests/run_cli.cmake)
  set_tests_properties(${T_NAME} PROPERTIES LABELS "cli;sweep;fault;badinput" ENVIRONMENT "${SOFTDECA_MPI_ENV}" TIMEOUT 120)
endfunction()

params_cli_test(NAME sweep_bad_unknown_effect
  ARGS sweep ${CMAKE_CURRENT_LIST_DIR}/specs/bad-unknown-effect.toml --out ${CMAKE_CURRENT_BINARY_DIR}/bad-unknown-effect.h5
  OUT ${CMAKE_CURRENT_BINARY_DIR}/bad-unknown-effect.h5
  EXIT 2 REGEX "bad-unknown-effect.toml: effects: unknown effect 'muscels' \\(known: elasticity, muscles, jaw, [^)]*\\)")
params_cli_test(NAME sweep_bad_muscles_without_jaw
  ARGS sweep ${CMAKE_CURRENT_LIST_DIR}/specs/bad-muscles-without-jaw.toml --out ${CMAKE_CURRENT_BINARY_DIR}/bad-muscles-without-jaw.h5
  OUT ${CMAKE_CURRENT_BINARY_DIR}/bad-muscles-without-jaw.h5
  EXIT 2 REGEX "bad-muscles-without-jaw.toml: expressions: 'expression jawOpen@0.5' moves the jaw, but effects list 'muscles' without 'jaw'")

# The table itself: softdeca info --parameters lists each key with default and range.
softdeca_add_cli_test(NAME cli_info_parameters ARGS info --parameters
  REGEX "MATERIAL\\.poisson +- +0\\.45 +-1 < poisson < 0\\.5.*solver\\.retries +- +3 +retries in 0\\.\\.20")
