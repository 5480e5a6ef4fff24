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
# A fixed per-vertex map ([local_materials] map_file) of the wrong length: exit 2 naming the file
# and column, checked by the driver against the results' skin before anything is written (the
# analytic program: the same driver, its 42-vertex skin, no template build; under 1 s).
add_test(NAME sweep_bad_effect_map_length COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:softdeca_sweep_analytic>
  "-DARGS=${_specs}/bad-effect-map-length.toml;--out;${CMAKE_CURRENT_BINARY_DIR}/bad-effect-map-length.h5" -DEXPECT_EXIT=2
  "-DREGEX=bad-map-short\\.csv: youngs_factor: expected 42 rows \\(one per skin vertex of the head\\), got 3"
  "-DNO_OUTPUT=${CMAKE_CURRENT_BINARY_DIR}/bad-effect-map-length.h5;${CMAKE_CURRENT_BINARY_DIR}/bad-effect-map-length.summary.json"
  -P ${PROJECT_SOURCE_DIR}/tests/run_cli.cmake)
set_tests_properties(sweep_bad_effect_map_length PROPERTIES LABELS "cli;sweep;fault;badinput" ENVIRONMENT "${SOFTDECA_MPI_ENV}"
  TIMEOUT 120)

add_test(NAME sweep_fem_effects COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/fem_effects.sh
  $<TARGET_FILE:softdeca_sweep_analytic> $<TARGET_FILE:${SWEEP_CLI_EXE}> ${PROJECT_SOURCE_DIR}
  ${CMAKE_CURRENT_BINARY_DIR}/fem_effects)
set_tests_properties(sweep_fem_effects PROPERTIES LABELS "mpi;pipeline" PROCESSORS 2 TIMEOUT 300
  ENVIRONMENT "${SOFTDECA_MPI_ENV}" SKIP_RETURN_CODE 77)
