# Test suite. Labels: unit, verification, stability, mpi, fault, slurm, pipeline.
#
# softdeca_add_test(NAME name SOURCES a.cpp ... [LIBS lib ...] [LABELS l ...] [RANKS n]
#                   [TIMEOUT s])
# builds one GoogleTest executable and registers it with ctest; RANKS > 1 runs it under mpiexec
# (as root, oversubscribed: see ENVIRONMENT.md). MPI tests use at most 2 ranks.
include(GoogleTest)
set(SOFTDECA_MPI_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")

add_library(softdeca_test_main STATIC test_main.cpp)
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

# Command-line tests: run `softdeca ARGS...` and check its exit code (and optionally a regex).
# softdeca_add_cli_test(NAME n ARGS ... [EXIT code] [REGEX r] [LABELS l])
function(softdeca_add_cli_test)
  cmake_parse_arguments(T "" "NAME;EXIT;REGEX" "ARGS;LABELS" ${ARGN})
  if(NOT DEFINED T_EXIT)
    set(T_EXIT 0)
  endif()
  add_test(NAME ${T_NAME} COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:softdeca> "-DARGS=${T_ARGS}"
    -DEXPECT_EXIT=${T_EXIT} "-DREGEX=${T_REGEX}" -P ${PROJECT_SOURCE_DIR}/tests/run_cli.cmake)
  set_tests_properties(${T_NAME} PROPERTIES LABELS "cli;${T_LABELS}" ENVIRONMENT "${SOFTDECA_MPI_ENV}"
    TIMEOUT 600)
endfunction()

add_subdirectory(core)
add_subdirectory(lhm)
add_subdirectory(fem)
add_subdirectory(sweep)
add_subdirectory(mpi)
