# Head FEM on the real template (level 4, one layer per tissue) and head scenes through the CLI.
softdeca_add_test(NAME fem_head_template SOURCES test_head_template.cpp LIBS softdeca_fem LABELS unit pipeline
  TIMEOUT 300)
softdeca_add_cli_test(NAME cli_simulate_head_bad_effect
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/bad_effect.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_bad_effect
  EXIT 2 REGEX "unknown effect 'gravityy'.*elasticity, muscles, jaw")
softdeca_add_cli_test(NAME cli_simulate_head_small
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/head_small.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_head_small
  EXIT 0 REGEX "frame smile: CONVERGED" LABELS pipeline)
softdeca_add_cli_test(NAME cli_simulate_head_bad_fat_targeting
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/bad_fat_targeting.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_bad_fat_targeting
  EXIT 2 REGEX "bad_fat_targeting.toml.*materials.fat_targeting.*0 <= fat_targeting <= 1")
