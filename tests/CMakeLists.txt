# Test suite. Labels (select with ctest -L; a test may carry several):
#   unit          one piece, fast (under ~10 s on the 2-core build machine; no whole stage)
#   verification  against analytic, finite-difference or 1-rank reference answers
#   pipeline      slow: more than ~10 s, or a whole stage end to end (template, rig, fit, head FEM,
#                 example scenes); never also `unit`
#   mpi           runs under mpiexec on 2 ranks (added by RANKS 2)
#   cli           runs the softdeca program (added by softdeca_add_cli_test)
#   fault         kill -9, signals, corrupted files, bad input (exit 2, nothing written)
#   sweep         the sweep's command-line tests
#   slurm         batch jobs on a local Slurm
#   infer         the inference library's own tests (src/infer/tests)
#   badinput      malformed input files: exit 2, the file and field named, earlier results kept
#                 byte for byte (tests/badinput; every EXIT 2 command-line test carries it too)
#   stability     hard cases of the head FEM stay numerically stable (fem/stability.hpp, quick set at
#                 small resolution; the full set is `softdeca study stability`, docs/stability.md)
#
# softdeca_add_test(NAME name SOURCES a.cpp ... [LIBS lib ...] [LABELS l ...] [RANKS n]
#                   [TIMEOUT s])
# builds one GoogleTest executable and registers it with ctest; RANKS > 1 runs it under mpiexec
# (as root, oversubscribed: see ENVIRONMENT.md). MPI tests use at most 2 ranks.
include(GoogleTest)
set(SOFTDECA_MPI_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")

add_library(softdeca_test_main STATIC test_main.cpp)
# tests include the shared fixtures (template_fixture.hpp) by name
target_include_directories(softdeca_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(softdeca_test_main PUBLIC GTest::gtest MPI::MPI_CXX softdeca_core)

function(softdeca_add_test)
  cmake_parse_arguments(T "" "NAME;RANKS;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_RANKS)
    set(T_RANKS 1)
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE softdeca_test_main ${T_LIBS})
  target_compile_definitions(${T_NAME} PRIVATE SOFTDECA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SOFTDECA_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(T_RANKS GREATER 1)
    add_test(NAME ${T_NAME} COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${T_RANKS}
      ${MPIEXEC_PREFLAGS} $<TARGET_FILE:${T_NAME}> ${MPIEXEC_POSTFLAGS})
    list(APPEND T_LABELS mpi)
  else()
    add_test(NAME ${T_NAME} COMMAND $<TARGET_FILE:${T_NAME}>)
  endif()
  set_tests_properties(${T_NAME} PROPERTIES LABELS "${T_LABELS}" PROCESSORS ${T_RANKS}
    TIMEOUT ${T_TIMEOUT} ENVIRONMENT "${SOFTDECA_MPI_ENV}")
endfunction()

# Command-line tests: run `softdeca ARGS...` through run_cli.cmake and check its exit code, and
# optionally its output, what it wrote and its summary.json.
# softdeca_add_cli_test(NAME n ARGS ... [EXIT code] [REGEX r] [LABELS l ...]
#                       [NO_OUTPUT path ...] [UNCHANGED path ...] [FRESH path ...]
#                       [SUMMARY file SUMMARY_CHECKS "key.path=value" "key.path>x" ...])
#   REGEX      must match stdout+stderr; programs echo paths, so require the field and the
#              expected range, not a file name from ARGS.
#   NO_OUTPUT  paths removed before the run that must not exist after it (nor staging beside them).
#   UNCHANGED  files/folders hashed before and after the run: must be identical (absent stays
#              absent). With EXIT 2 and neither given, the --out argument is checked UNCHANGED, so
#              every bad-input test checks that nothing was written. EXIT 2 adds the label fault.
#   FRESH      paths removed before the run (e.g. the --out folder whose summary.json is checked).
#   SUMMARY    a summary.json checked after the run (run_cli.cmake: "=", ">" and "<" checks).
function(softdeca_add_cli_test)
  cmake_parse_arguments(T "" "NAME;EXIT;REGEX;SUMMARY" "ARGS;LABELS;NO_OUTPUT;UNCHANGED;FRESH;SUMMARY_CHECKS" ${ARGN})
  if(NOT DEFINED T_EXIT)
    set(T_EXIT 0)
  endif()
  if(T_EXIT EQUAL 2)
    list(APPEND T_LABELS fault badinput)
  endif()
  if(T_EXIT EQUAL 2 AND NOT T_NO_OUTPUT AND NOT T_UNCHANGED)
    list(FIND T_ARGS "--out" _at)
    if(_at GREATER -1)
      math(EXPR _at "${_at} + 1")
      list(LENGTH T_ARGS _n)
      if(_at LESS _n)
        list(GET T_ARGS ${_at} T_UNCHANGED)
      endif()
    endif()
  endif()
  add_test(NAME ${T_NAME} COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:softdeca> "-DARGS=${T_ARGS}"
    -DEXPECT_EXIT=${T_EXIT} "-DREGEX=${T_REGEX}" "-DNO_OUTPUT=${T_NO_OUTPUT}" "-DUNCHANGED=${T_UNCHANGED}"
    "-DFRESH=${T_FRESH}" "-DSUMMARY=${T_SUMMARY}" "-DSUMMARY_CHECKS=${T_SUMMARY_CHECKS}" -P ${PROJECT_SOURCE_DIR}/tests/run_cli.cmake)
  set(_labels cli ${T_LABELS})
  list(REMOVE_DUPLICATES _labels)
  set_tests_properties(${T_NAME} PROPERTIES LABELS "${_labels}" ENVIRONMENT "${SOFTDECA_MPI_ENV}"
    TIMEOUT 600)
endfunction()

add_subdirectory(core)
add_subdirectory(lhm)
add_subdirectory(fem)
add_subdirectory(sweep)
add_subdirectory(mpi)
add_subdirectory(train)
add_subdirectory(badinput)
