# The open mouth on the template (level 3, one layer): the tets cut along the lip line.
softdeca_add_test(NAME fem_mouth_cut SOURCES test_mouth_cut.cpp LIBS softdeca_fem LABELS unit TIMEOUT 120)
softdeca_add_cli_test(NAME cli_simulate_head_bad_mouth_cut
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/bad_mouth_cut.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_bad_mouth_cut
  EXIT 2 REGEX "bad_mouth_cut\\.toml: head\\.mouth_cut: expected true or false"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_bad_mouth_cut)
# A head scene with the cut: summary.json reports the cut and the resolved Newton tolerance.
softdeca_add_cli_test(NAME cli_simulate_head_mouth_cut
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/mouth_cut_small.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_mouth_cut_small
  SUMMARY ${CMAKE_CURRENT_BINARY_DIR}/out_mouth_cut_small/summary.json
  SUMMARY_CHECKS "valid=true" "head.mouth_cut.applied=true" "head.mouth_cut.duplicated_nodes>0"
                 "solver.rtol_from=head-frame default" "solver.rtol>9e-6" "solver.rtol<1.1e-5")
