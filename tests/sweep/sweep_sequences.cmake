# Sequences in the sweep (issue 12): bad [[sequences]] and inertia input through the real program
# (exit 2, nothing written), and the FEM sequence sweep on 1 and 2 ranks, killed and restarted,
# with a failing frame (tests/sweep/fem_sequence.sh). Included after sweep.cmake (sweep_cli_test).
foreach(_bad sequence-missing-csv sequence-column sequence-start sequence-frames inertia-no-sequence
             stiffness-damping)
  sweep_cli_test(NAME sweep_bad_${_bad} ARGS sweep ${_specs}/bad-${_bad}.toml --out
    ${CMAKE_CURRENT_BINARY_DIR}/bad-${_bad}.h5 EXIT 2
    REGEX "(bad-${_bad}\\.toml|bad-column\\.csv): ([A-Za-z0-9_.]+(\\[[0-9]+\\][A-Za-z0-9_.]*)?|line [0-9]+, column [0-9]+): (.*)(does not exist|unknown column|no frame at start|asks for|integrates the frames|expected)"
    NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/bad-${_bad}.h5 ${CMAKE_CURRENT_BINARY_DIR}/bad-${_bad}.summary.json)
endforeach()

add_test(NAME sweep_fem_sequence COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/fem_sequence.sh
  $<TARGET_FILE:softdeca_sweep_analytic> $<TARGET_FILE:${SWEEP_CLI_EXE}> ${PROJECT_SOURCE_DIR}
  ${CMAKE_CURRENT_BINARY_DIR}/fem_sequence)
set_tests_properties(sweep_fem_sequence PROPERTIES LABELS "fault;mpi;pipeline" PROCESSORS 2 TIMEOUT 600
  ENVIRONMENT "${SOFTDECA_MPI_ENV}" SKIP_RETURN_CODE 77)
