# merge / sweep-status errors: merge_results leaves no *.merging.* temporary and no output on bad
# input (unit), and under `mpirun -n 2` an error on rank 0 reaches rank 1, so both commands exit 2
# instead of hanging (TIMEOUT 60 turns a hang into a failure).
softdeca_add_test(NAME sweep_merge_errors SOURCES test_merge_errors.cpp LIBS softdeca_sweep LABELS unit fault)
set_tests_properties(sweep_merge_errors PROPERTIES FIXTURES_SETUP sweep_merge_conflict)

# The program as in sweep.cmake (that fragment is included after this one).
set(_merge_exe softdeca)  # softdeca_sweep_tools and SOFTDECA_SWEEP_FEM are gone: softdeca always has the FEM
set(_me ${CMAKE_CURRENT_BINARY_DIR}/merge_errors)
function(merge_mpi_test name regex out)
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DEXE=${MPIEXEC_EXECUTABLE}
    "-DARGS=${MPIEXEC_NUMPROC_FLAG};2;${MPIEXEC_PREFLAGS};$<TARGET_FILE:${_merge_exe}>;${ARGN}" "-DOUT=${out}"
    "-DREGEX=${regex}" -P ${PROJECT_SOURCE_DIR}/tests/lhm/scripts/run_bad_input.cmake)
  set_tests_properties(${name} PROPERTIES LABELS "cli;mpi;fault;badinput" PROCESSORS 2 TIMEOUT 60
    ENVIRONMENT "${SOFTDECA_MPI_ENV}")
endfunction()
merge_mpi_test(sweep_merge_missing_mpi "missing\\.h5" ${_me}/x.h5 merge ${_me}/missing.h5 --out ${_me}/x.h5)
merge_mpi_test(sweep_status_missing_mpi "missing\\.h5" ${_me}/none sweep-status ${_me}/missing.h5)
merge_mpi_test(sweep_merge_conflict_mpi "conflict_b\\.h5: /samples/positions: row" ${_me}/conflict_merged.h5
  merge ${_me}/conflict_a.h5 ${_me}/conflict_b.h5 --out ${_me}/conflict_merged.h5)
set_tests_properties(sweep_merge_conflict_mpi PROPERTIES FIXTURES_REQUIRED sweep_merge_conflict)
