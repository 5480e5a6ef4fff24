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
  EXIT 2 REGEX "--rows: 'some' \\(expected held-out or all\\)" LABELS unit)
