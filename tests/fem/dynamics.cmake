# Effect "inertia" (fem/time_integration, effects/inertia.cpp). This fragment is included before
# example_scenes.cmake (fragments are globbed in order), so the checks of the example scenes
# inputs/scenes/{dynamics,all-effects}.toml are set here.
softdeca_add_test(NAME fem_inertia SOURCES test_inertia.cpp LIBS softdeca_fem softdeca_sweep LABELS unit verification)
# dynamics.toml: the abrupt smile overshoots its static equilibrium and settles (level 3, one layer).
softdeca_add_test(NAME fem_inertia_head SOURCES test_inertia_head.cpp LIBS softdeca_fem softdeca_lhm LABELS pipeline
  TIMEOUT 300)

# dynamics: every frame after the first two time steps (20 frames), no restart, rung down at the end;
# the lumped masses count the tissue inside the skin (0.83 kg, a third of the 2.51 kg tet shell).
set(_checks_dynamics "effects.inertia.steps=40" "effects.inertia.restarts=0" "effects.inertia.peak_kinetic_energy_mJ>0"
    "effects.inertia.final_to_peak_kinetic_energy<0.01" "effects.inertia.seconds.frames.1>0" "inverted_tets=0"
    "effects.inertia.inside_skin_share<0.5" "effects.inertia.shell_mass_kg>2" "effects.inertia.mass_kg>0.5")
set(_labels_dynamics pipeline)
# all-effects: every effect ran and reported (contact does not exist).
set(_checks_all-effects "effects.inertia.steps>4" "effects.gravity.total_force_N>10"
    "effects.paralysis.paralysed_tets>0" "effects.weight-change.target_fat_volume_factor>1.09"
    "effects.local-materials.materials>3" "effects.effects.7=inertia" "inverted_tets=0")
set(_labels_all-effects pipeline)

# Bad input: exit 2, a message naming file, field and expected range, nothing written.
set(_bad_regex_interval "inertia_bad_interval\\.toml: inertia\\.frame_interval: got 0, expected 0 < frame_interval <= 10 s")
set(_bad_regex_damping "inertia_bad_damping\\.toml: inertia\\.damping: got nan, expected 0 <= damping <= 1000000 1/s")
set(_bad_regex_density "inertia_bad_density\\.toml: materials\\.fat\\.density: got inf, expected density > 0 kg/m\\^3")
set(_bad_regex_scheme "inertia_bad_scheme\\.toml: inertia\\.scheme: got 'rk4', expected one of: euler, bdf2, newmark")
set(_bad_regex_substeps "inertia_bad_substeps\\.toml: inertia\\.substeps: got 0, expected substeps in 1\\.\\.1000")
set(_bad_regex_stiffness "inertia_bad_stiffness\\.toml: inertia\\.stiffness_damping: got -0\\.002, expected 0 <= stiffness_damping <= 10 s")
foreach(_b interval damping density scheme substeps stiffness)
  softdeca_add_cli_test(NAME cli_simulate_inertia_bad_${_b}
    ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/inertia_bad_${_b}.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_inertia_bad_${_b}
    EXIT 2 REGEX "${_bad_regex_${_b}}" NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_inertia_bad_${_b})
endforeach()
softdeca_add_cli_test(NAME cli_simulate_inertia_no_sequence
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/inertia_no_sequence.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_inertia_no_sequence
  EXIT 2 REGEX "inertia_no_sequence\\.toml: effects: 'inertia' integrates frames in time: give a \\[sequence\\]"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_inertia_no_sequence)
