# softdeca train / eval on bad input: exit 2, a message naming the field and the expected
# range, nothing written (softdeca_add_cli_test checks --out unchanged for EXIT 2).
set(_out ${CMAKE_CURRENT_BINARY_DIR}/cli_out)
softdeca_add_cli_test(NAME train_missing_results
  ARGS train ${CMAKE_CURRENT_BINARY_DIR}/no-such-results.h5 --out ${_out}/missing
  EXIT 2 REGEX "no such file \\(expected a results \\.h5\\)" LABELS unit)
softdeca_add_cli_test(NAME train_config_unknown_key
  ARGS train ${CMAKE_CURRENT_BINARY_DIR}/no-such-results.h5 --out ${_out}/unknown_key
       --config ${CMAKE_CURRENT_SOURCE_DIR}/configs/unknown_key.toml
  EXIT 2 REGEX "train\\.epoch: unknown key \\(expected one of pca\\.correction_variance" LABELS unit)
softdeca_add_cli_test(NAME train_config_out_of_range
  ARGS train ${CMAKE_CURRENT_BINARY_DIR}/no-such-results.h5 --out ${_out}/range
       --config ${CMAKE_CURRENT_SOURCE_DIR}/configs/epochs_zero.toml
  EXIT 2 REGEX "train\\.epochs: bad value \\(expected an integer in \\[1, 1000000\\]\\)" LABELS unit)
softdeca_add_cli_test(NAME eval_missing_model
  ARGS eval ${CMAKE_CURRENT_BINARY_DIR}/no-such-model.sdm ${CMAKE_CURRENT_BINARY_DIR}/no-such-results.h5
       --out ${_out}/eval
  EXIT 2 REGEX "no such file \\(expected a \\.sdm model file\\)" LABELS unit)
softdeca_add_cli_test(NAME eval_bad_rows_choice
  ARGS eval ${CMAKE_CURRENT_BINARY_DIR}/no-such-model.sdm ${CMAKE_CURRENT_BINARY_DIR}/no-such-results.h5
       --out ${_out}/eval_rows --rows some
  EXIT 2 REGEX "--rows: 'some' \\(expected test, validation, train or all\\)" LABELS unit)

# End to end on the tiny file that train_unit writes (fixture train_tiny): train, then eval on
# the test rows (its default); summaries checked; a file with no usable row exits 2.
set(_tiny ${CMAKE_CURRENT_BINARY_DIR}/tiny.h5)
set_tests_properties(train_unit PROPERTIES FIXTURES_SETUP train_tiny)
softdeca_add_cli_test(NAME train_cli_tiny
  ARGS train ${_tiny} --out ${_out}/model --config ${CMAKE_CURRENT_SOURCE_DIR}/configs/tiny.toml
  FRESH ${_out}/model LABELS unit
  SUMMARY ${_out}/model/summary.json
  SUMMARY_CHECKS "ok=true" "dataset.usable_rows=96" "split.train_rows=24" "split.validation_rows=30"
                 "split.test_rows=42"
                 "sizes.D_id=1" "sizes.D_mat=8" "training.hypernet_epochs=300")
softdeca_add_cli_test(NAME eval_cli_tiny
  ARGS eval ${_out}/model ${_tiny} --out ${_out}/eval
  FRESH ${_out}/eval LABELS unit
  SUMMARY ${_out}/eval/summary.json
  SUMMARY_CHECKS "ok=true" "rows_choice=test" "rows=42" "model.count=2016")
softdeca_add_cli_test(NAME train_cli_no_usable_row
  ARGS train ${CMAKE_CURRENT_BINARY_DIR}/tiny_pending.h5 --out ${_out}/pending
  EXIT 2 REGEX "/samples/status: no usable row \\(expected rows with status 1 and stats valid 1\\)" LABELS unit)
set_tests_properties(train_cli_tiny train_cli_no_usable_row PROPERTIES FIXTURES_REQUIRED train_tiny)
set_tests_properties(train_cli_tiny PROPERTIES FIXTURES_SETUP train_tiny_model)
set_tests_properties(eval_cli_tiny PROPERTIES FIXTURES_REQUIRED "train_tiny;train_tiny_model")
