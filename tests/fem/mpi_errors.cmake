# Under `mpirun -n 2`, a bad --out found on rank 0 reaches rank 1 (core/rank0.hpp), so
# `softdeca simulate` exits 2 instead of hanging (TIMEOUT 60 turns a hang into a failure); a mesh
# scene checks its --out before the solve. inputs/scenes is a folder with files but no
# summary.json, which no command may replace.
foreach(_scene ${PROJECT_SOURCE_DIR}/inputs/scenes/bar_stretch.toml ${PROJECT_SOURCE_DIR}/tests/fem/scenes/head_small.toml)
  get_filename_component(_name ${_scene} NAME_WE)
  add_test(NAME fem_simulate_bad_out_mpi_${_name} COMMAND ${CMAKE_COMMAND} -DEXE=${MPIEXEC_EXECUTABLE}
    "-DARGS=${MPIEXEC_NUMPROC_FLAG};2;${MPIEXEC_PREFLAGS};$<TARGET_FILE:softdeca>;simulate;${_scene};--out;${PROJECT_SOURCE_DIR}/inputs/scenes"
    -DEXPECT_EXIT=2 "-DREGEX=inputs/scenes: --out: is a folder with files but no summary.json"
    -P ${PROJECT_SOURCE_DIR}/tests/run_cli.cmake)
  set_tests_properties(fem_simulate_bad_out_mpi_${_name} PROPERTIES LABELS "cli;mpi;fault;badinput" PROCESSORS 2 TIMEOUT 60
    ENVIRONMENT "${SOFTDECA_MPI_ENV}")
endforeach()
