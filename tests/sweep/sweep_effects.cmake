# Effect settings sampled per row ([materials.gravity|paralysis|weight_change|local_materials],
# issue 12): bad input through the real program (exit 2, nothing written) and the FEM sweep on 2
# ranks vs 1 rank, checked against the same values fixed in the effects' tables
# (tests/sweep/fem_effects.sh). Included after sweep.cmake (sweep_cli_test, _specs).
foreach(_bad effect-not-listed effect-range effect-region effect-twice effect-paralysis effect-key)
  sweep_cli_test(NAME sweep_bad_${_bad} ARGS sweep ${_specs}/bad-${_bad}.toml --out
    ${CMAKE_CURRENT_BINARY_DIR}/bad-${_bad}.h5 EXIT 2
    REGEX "bad-${_bad}\\.toml: materials\\.(gravity|paralysis|weight_change|local_materials)[A-Za-z_.]*: (unknown|samples settings|nothing is paralysed|got|also set)"
    NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/bad-${_bad}.h5 ${CMAKE_CURRENT_BINARY_DIR}/bad-${_bad}.summary.json)
endforeach()

add_test(NAME sweep_fem_effects COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/fem_effects.sh
  $<TARGET_FILE:softdeca_sweep_analytic> $<TARGET_FILE:${SWEEP_CLI_EXE}> ${PROJECT_SOURCE_DIR}
  ${CMAKE_CURRENT_BINARY_DIR}/fem_effects)
set_tests_properties(sweep_fem_effects PROPERTIES LABELS "mpi;pipeline" PROCESSORS 2 TIMEOUT 300
  ENVIRONMENT "${SOFTDECA_MPI_ENV}" SKIP_RETURN_CODE 77)
