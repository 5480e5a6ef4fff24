# Head FEM on the real template (level 4, two layers per tissue) and head scenes through the CLI.
softdeca_add_test(NAME fem_head_template SOURCES test_head_template.cpp LIBS softdeca_fem LABELS pipeline
  TIMEOUT 300)
softdeca_add_cli_test(NAME cli_simulate_head_bad_effect
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/bad_effect.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_bad_effect
  EXIT 2 REGEX "bad_effect\\.toml: effects: unknown effect 'gravityy' \\(known: elasticity, muscles, jaw, [^)]*gravity[^)]*\\)"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_bad_effect)
# Two frames (jaw, smile) of a level-2 template: both converge and stay valid.
softdeca_add_cli_test(NAME cli_simulate_head_small
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/head_small.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_head_small
  EXIT 0 REGEX "frame smile: CONVERGED" LABELS pipeline
  FRESH ${CMAKE_CURRENT_BINARY_DIR}/out_head_small SUMMARY ${CMAKE_CURRENT_BINARY_DIR}/out_head_small/summary.json
  SUMMARY_CHECKS "converged=true" "valid=true" "inverted_tets=0" "frames.0.name=jaw" "frames.1.name=smile"
                 "frames.0.max_displacement_mm>0" "frames.1.max_displacement_mm>0"
                 "linear_fat_volume=true" "linear_fat_volume_seconds>0" "frames.1.linear_fat_volume_change_percent<100"
                 "intersection_checks.lips=false" "intersection_checks.eyelids=false")
softdeca_add_cli_test(NAME cli_simulate_head_bad_fat_targeting
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/bad_fat_targeting.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_bad_fat_targeting
  EXIT 2 REGEX "bad_fat_targeting\\.toml: materials\\.fat_targeting: [^\n]*expected 0 <= fat_targeting <= 1"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_bad_fat_targeting)
