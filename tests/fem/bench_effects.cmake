# softdeca bench effects at a small resolution: every case runs, stays valid and is reported
# against its baseline (contact and contact-teeth against mouth-cut, on the cut template; their
# lips do not cross in the embedded skin; contact-eyelids against mouth-cut-eyes on the eye frame:
# the rig's lids cross, the embedded skin's do not), with the head frames' Newton tolerance of softdeca simulate
# (rtol 1e-5); the figures themselves come from a run at a larger level. Level 3 since template
# version 3: at level 2 the mouth cut found 3 cut faces and the contact rows took 1,292 and 1,308
# Newton its (265 and 218 s; 2026-12-21).
# The level-3 template and its activations (plain and mouth-cut) come from the example scenes'
# cache, which example_scene_contact fills (as the level-3 contact studies, stability.cmake).
set(_be ${PROJECT_BINARY_DIR}/tests/fem/cli_out/bench_effects)
set(_be_cache ${CMAKE_CURRENT_BINARY_DIR}/example_scenes/outputs/cache/template-L3-l1)
softdeca_add_cli_test(NAME cli_bench_effects_small
  ARGS bench effects --out ${_be} --level 3 --layers 1 --repeat 1 --cache ${_be_cache}
  FRESH ${_be} SUMMARY ${_be}/summary.json
  SUMMARY_CHECKS "bench=effects" "rtol>0.0000099" "rtol<0.0000101" "cases.0.case=baseline" "cases.0.valid=true" "cases.1.case=gravity" "cases.1.valid=true"
                 "cases.2.valid=true" "cases.3.valid=true" "cases.4.valid=true" "cases.5.case=inertia" "cases.5.valid=true"
                 "cases.5.time_steps=4" "cases.6.case=all" "cases.6.valid=true"
                 "cases.1.max_skin_change_vs_baseline_mm>0.1" "cases.2.max_skin_change_vs_baseline_mm>0.1"
                 "cases.7.case=mouth-cut" "cases.7.valid=true" "cases.8.case=contact" "cases.8.valid=true"
                 "cases.8.baseline=mouth-cut" "cases.8.lip_self_intersections.embedded=0"
                 "cases.9.case=contact-teeth" "cases.9.valid=true" "cases.9.lip_self_intersections.embedded=0"
                 "cases.10.case=mouth-cut-eyes" "cases.10.valid=true" "cases.11.case=contact-eyelids" "cases.11.valid=true"
                 "cases.11.baseline=mouth-cut-eyes" "cases.11.contact_eyelids=true" "cases.11.eyelid_self_intersections.embedded=0"
                 "cases.11.eyelid_self_intersections.linear>0"
  REGEX "\\| all \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+ \\|"
  LABELS pipeline)
set_tests_properties(cli_bench_effects_small PROPERTIES DEPENDS example_scene_contact)
