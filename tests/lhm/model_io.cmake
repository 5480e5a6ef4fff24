# model.h5 validation: every dataset range-checked on load (corrupted copies of a small template),
# and `softdeca simulate` of a head scene on a corrupted model folder exits 2 naming the dataset.
softdeca_add_test(NAME lhm_model_io SOURCES test_model_io.cpp LIBS softdeca_lhm LABELS pipeline fault TIMEOUT 600)
set_tests_properties(lhm_model_io PROPERTIES FIXTURES_SETUP lhm_model_io_cli)
set(_mio ${PROJECT_BINARY_DIR}/tests/lhm/model_io_cli)
add_test(NAME lhm_model_io_cli_simulate COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:softdeca>
  "-DARGS=simulate;${_mio}/bad_model_scene.toml;--out;${_mio}/simulate_out" "-DOUT=${_mio}/simulate_out"
  "-DREGEX=bad_model/model\\.h5: /embedding/tet: .*expected tet index" -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/run_bad_input.cmake)
set_tests_properties(lhm_model_io_cli_simulate PROPERTIES FIXTURES_REQUIRED lhm_model_io_cli LABELS "cli;fault"
  ENVIRONMENT "${SOFTDECA_MPI_ENV}" TIMEOUT 300)
