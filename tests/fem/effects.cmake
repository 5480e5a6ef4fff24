# The optional head effects (src/fem/effects/: gravity, paralysis, weight-change, local-materials).
softdeca_add_test(NAME fem_effects SOURCES test_effects.cpp LIBS softdeca_fem softdeca_sweep LABELS unit verification)
softdeca_add_test(NAME fem_effects_template SOURCES test_effects_template.cpp LIBS softdeca_fem LABELS pipeline
  TIMEOUT 300)

# Checks of the example scenes inputs/scenes/{gravity,palsy,weight,local-material}.toml, run by
# example_scenes.cmake (this fragment is included before it: fragments are globbed in order).
# gravity: lying on the back, the change (0, +1 g, -1 g) on the 0.82 kg of soft tissue inside the
# skin (a third of the 2.5 kg tet shell at level 3) moves the skin.
set(_checks_gravity "effects.gravity.change_mm_s2.1>9809" "effects.gravity.change_mm_s2.2<-9809"
    "effects.gravity.total_force_N>8" "effects.gravity.total_force_N<16" "effects.gravity.inside_skin_share<0.5"
    "effects.gravity.shell_mass_kg>2" "max_displacement_mm>0.1" "max_displacement_mm<10" "inverted_tets=0"
    "effects.gravity.seconds.frames.0>0")
# palsy: the left half of the tissue gets no activation, so the smile reproduces well under the
# healthy scene's share (0.70 with the same settings, measured).
set(_checks_palsy "effects.paralysis.paralysed_tets>3000" "effects.paralysis.mean_activation_scale<0.6"
    "rig_share<0.6" "rig_share>0.1" "inverted_tets=0")
# weight: the equilibrium fat volume within 2 % of the factor 1.2 (measured +17.7 %).
set(_checks_weight "effects.weight-change.target_fat_volume_factor>1.1999" "fat_volume_change_percent>17.6"
    "fat_volume_change_percent<22.4" "inverted_tets=0")
# local-material: materials re-slotted per (layer, multiplier), every listed region present.
set(_checks_local-material "effects.local-materials.materials>3" "effects.local-materials.max_multiplier>3.99"
    "effects.local-materials.regions.cheek_left.tets>0" "effects.local-materials.regions.lips.tets>0"
    "inverted_tets=0")
foreach(_n gravity palsy weight local-material)
  set(_labels_${_n} pipeline)
endforeach()

# Bad input: exit 2, a message naming file, field and expected range, nothing written.
set(_bad_regex_gravity "effects_bad_gravity\\.toml: gravity\\.direction: expected an array of 3 finite numbers")
set(_bad_regex_region "effects_bad_region\\.toml: local_materials\\.youngs\\.cheeks: unknown face region 'cheeks' \\(known: forehead,")
set(_bad_regex_factor "effects_bad_factor\\.toml: weight_change\\.fat_volume_factor: got 1\\.6, expected 0\\.7 <= fat_volume_factor <= 1\\.5")
set(_bad_regex_muscle "effects_bad_muscle\\.toml: paralysis\\.muscles: unknown muscle 'zygomaticus_maximus_L' \\(known: frontalis_L,")
set(_bad_regex_map "effects_short_map\\.csv: youngs_factor: expected [0-9]+ rows \\(one per skin vertex of the head\\), got 3")
set(_bad_regex_unlisted "effects_bad_unlisted\\.toml: gravity: \\[gravity\\] is given but the effect 'gravity' is not listed")
set(_bad_regex_nojaw "effects_bad_nojaw\\.toml: frames\\[1\\]\\.weights: 'frame open' moves the jaw, but effects list 'muscles' without 'jaw'")
foreach(_b gravity region factor muscle map unlisted nojaw)
  softdeca_add_cli_test(NAME cli_simulate_effects_bad_${_b}
    ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/effects_bad_${_b}.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_effects_bad_${_b}
    EXIT 2 REGEX "${_bad_regex_${_b}}" NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_effects_bad_${_b})
endforeach()
