# Sweep: spec parsing, sampling designs, results schema (unit); the MPI driver with the analytic
# test evaluator (2 ranks); CLI bad input; fault injection (kill -9, signals, corrupted files);
# Slurm jobs on a local Slurm (label slurm).
softdeca_add_test(NAME sweep_spec SOURCES test_spec.cpp LIBS softdeca_sweep LABELS unit)
softdeca_add_test(NAME sweep_sampling SOURCES test_sampling.cpp LIBS softdeca_sweep LABELS unit)
softdeca_add_test(NAME sweep_results SOURCES test_results.cpp LIBS softdeca_sweep LABELS unit)

# The analytic stand-in for the FEM: test code only, never part of softdeca.
add_library(softdeca_analytic_evaluator STATIC ${CMAKE_CURRENT_LIST_DIR}/analytic_evaluator.cpp)
target_link_libraries(softdeca_analytic_evaluator PUBLIC softdeca_sweep softdeca_lhm)
add_executable(softdeca_sweep_analytic ${CMAKE_CURRENT_LIST_DIR}/sweep_analytic_main.cpp)
target_link_libraries(softdeca_sweep_analytic PRIVATE softdeca_analytic_evaluator softdeca_mpi CLI11::CLI11)

# The CLI tests run softdeca itself.
set(SWEEP_CLI_EXE softdeca)
function(sweep_cli_test)
  cmake_parse_arguments(T "" "NAME;EXIT;REGEX" "ARGS;NO_OUTPUT" ${ARGN})
  add_test(NAME ${T_NAME} COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:${SWEEP_CLI_EXE}> "-DARGS=${T_ARGS}"
    -DEXPECT_EXIT=${T_EXIT} "-DREGEX=${T_REGEX}" "-DNO_OUTPUT=${T_NO_OUTPUT}" -P ${PROJECT_SOURCE_DIR}/tests/run_cli.cmake)
  set(_labels cli sweep fault)
  if(T_EXIT EQUAL 2)
    list(APPEND _labels badinput)
  endif()
  set_tests_properties(${T_NAME} PROPERTIES LABELS "${_labels}" ENVIRONMENT "${SOFTDECA_MPI_ENV}" TIMEOUT 120)
endfunction()

softdeca_add_test(NAME sweep_driver SOURCES test_driver.cpp LIBS softdeca_mpi softdeca_analytic_evaluator
  RANKS 2 LABELS unit TIMEOUT 300)

# Bad input through the real program: exit code 2, nothing written.
set(_specs ${CMAKE_CURRENT_LIST_DIR}/specs)
foreach(_bad unknown-key empty-range min-gt-max zero-count bad-poisson unknown-shape bad-kind bad-csv-column
             fat-targeting zero-strength models-mixed models-folder)
  sweep_cli_test(NAME sweep_bad_${_bad} ARGS sweep ${_specs}/bad-${_bad}.toml --out
    ${CMAKE_CURRENT_BINARY_DIR}/bad-${_bad}.h5 EXIT 2 REGEX "(bad-${_bad}\\.toml|bad-column\\.csv): ([A-Za-z0-9_.]+(\\[[0-9]+\\][A-Za-z0-9_.]*)?|line [0-9]+, column [0-9]+): "
    NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/bad-${_bad}.h5 ${CMAKE_CURRENT_BINARY_DIR}/bad-${_bad}.summary.json)
endforeach()
sweep_cli_test(NAME sweep_out_is_directory ARGS sweep ${PROJECT_SOURCE_DIR}/inputs/sweeps/tiny.toml
  --out ${CMAKE_CURRENT_BINARY_DIR} EXIT 2 REGEX "--out: is a directory \\(expected")
sweep_cli_test(NAME sweep_bad_slice ARGS sweep ${PROJECT_SOURCE_DIR}/inputs/sweeps/tiny.toml
  --out ${CMAKE_CURRENT_BINARY_DIR}/slice.h5 --slice 3/2 EXIT 2 REGEX "--slice: expected i/n"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/slice.h5 ${CMAKE_CURRENT_BINARY_DIR}/slice.summary.json)
sweep_cli_test(NAME sweep_demo_spec_parses ARGS sweep ${PROJECT_SOURCE_DIR}/inputs/sweeps/demo.toml
  --out ${CMAKE_CURRENT_BINARY_DIR} EXIT 2 REGEX "--out: is a directory \\(expected")
sweep_cli_test(NAME sweep_train_spec_parses ARGS sweep ${PROJECT_SOURCE_DIR}/inputs/sweeps/train.toml
  --out ${CMAKE_CURRENT_BINARY_DIR} EXIT 2 REGEX "--out: is a directory \\(expected")
sweep_cli_test(NAME sweep_train_l3_spec_parses ARGS sweep ${PROJECT_SOURCE_DIR}/inputs/sweeps/train-l3.toml
  --out ${CMAKE_CURRENT_BINARY_DIR} EXIT 2 REGEX "--out: is a directory \\(expected")

# Shell-level tests of the driver through the analytic program (and softdeca merge/sweep-status).
foreach(_t fault_kill signal_restart slurm_jobs fem_restart rtol_restart physics_restart)
  if(_t STREQUAL "slurm_jobs")
    set(_labels "slurm")
    set(_timeout 900)
  elseif(_t STREQUAL "fem_restart")
    set(_labels "fault;mpi;pipeline")
    set(_timeout 600)
  else()
    set(_labels "fault;mpi")
    set(_timeout 300)
  endif()
  add_test(NAME sweep_${_t} COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/${_t}.sh
    $<TARGET_FILE:softdeca_sweep_analytic> $<TARGET_FILE:${SWEEP_CLI_EXE}> ${PROJECT_SOURCE_DIR}
    ${CMAKE_CURRENT_BINARY_DIR}/${_t})
  set_tests_properties(sweep_${_t} PROPERTIES LABELS "${_labels}" PROCESSORS 2 TIMEOUT ${_timeout}
    ENVIRONMENT "${SOFTDECA_MPI_ENV}" SKIP_RETURN_CODE 77)
endforeach()
