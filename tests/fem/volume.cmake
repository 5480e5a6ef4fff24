# Issue 9 item 3 (docs/fem-head.md, "Isochoric targets: volume against the rig"): on the demo
# frame at L4-K2 the FEM changes the fat's and the skin-enclosed volume less than the linear rig
# (summary.json frames.N.skin_volume_within_rig / fat_volume_within_rig: |dV_FEM| < |dV_rig|),
# and the smile keeps item 5's rig share >= 0.9 without the detail layer. Measured 2026-12-21
# (lip_release 18, the default since physics version 7; 22 fails): demo skin -0.515 % against -0.545 %, fat -0.114 % against -0.234 %, smile
# 0.927. About 16 s with the template build (its cache below the test's folder).
set(_volume_out ${CMAKE_CURRENT_BINARY_DIR}/volume_demo)
file(MAKE_DIRECTORY ${_volume_out})
softdeca_add_cli_test(NAME cli_simulate_volume_demo
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/volume_demo.toml --out ${_volume_out}/out
  EXIT 0 REGEX "frame smile: CONVERGED" LABELS pipeline
  FRESH ${_volume_out}/out SUMMARY ${_volume_out}/out/summary.json
  SUMMARY_CHECKS "valid=true" "frames.0.name=demo" "frames.0.skin_volume_within_rig=true"
                 "frames.0.fat_volume_within_rig=true" "frames.1.name=smile" "frames.1.rig_share_without_detail>0.9")
set_tests_properties(cli_simulate_volume_demo PROPERTIES WORKING_DIRECTORY ${_volume_out})
