# softdeca import (lhm-import): pieces and the round trip as GoogleTests, the command on bad rigs
# and (when ../shared/data/external is beside the repository) on the ICT-FaceKit rig.
softdeca_add_test(NAME lhm_import SOURCES test_import.cpp LIBS softdeca_lhm LABELS pipeline TIMEOUT 600)
softdeca_add_test(NAME lhm_import_fixtures SOURCES test_import_fixtures.cpp LIBS softdeca_lhm LABELS unit)
set(_imp_out ${PROJECT_BINARY_DIR}/test_out/import)
set(_imp_bad ${_imp_out}/bad_rigs)
set_tests_properties(lhm_import_fixtures PROPERTIES FIXTURES_SETUP import_bad_rigs)

# ---- bad input: exit 2, the problem and the expected range named, nothing written ----
function(import_bad_input name regex)
  softdeca_add_cli_test(NAME ${name} EXIT 2 REGEX "${regex}" ARGS import ${ARGN})
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED import_bad_rigs)
endfunction()
import_bad_input(cli_import_no_targets "no_targets\\.glb: morph targets: [^\n]*\\(expected the ARKit blendshapes"
  ${_imp_bad}/no_targets.glb --out ${_imp_out}/bad_out)
import_bad_input(cli_import_nan "nan\\.glb: [^\n]*POSITION: non-finite coordinates \\(expected finite"
  ${_imp_bad}/nan.glb --out ${_imp_out}/bad_out)
import_bad_input(cli_import_tiny_skin "tiny\\.glb: skin: [^\n]*has 6 vertices \\(expected at least 100\\)"
  ${_imp_bad}/tiny.glb --out ${_imp_out}/bad_out)
import_bad_input(cli_import_unknown_skin_mesh "sphere\\.glb: --skin-mesh: no mesh named 'face' \\(expected one of: skin\\)"
  ${_imp_bad}/sphere.glb --skin-mesh face --out ${_imp_out}/bad_out)
import_bad_input(cli_import_bad_units "--units: got 'inch', expected m, cm or mm"
  ${_imp_bad}/sphere.glb --units inch --out ${_imp_out}/bad_out)
import_bad_input(cli_import_wrong_units "sphere\\.glb: --units: [^\n]*mm tall[^\n]*\\(expected 100\\.\\.800 mm"
  ${_imp_bad}/sphere.glb --units mm --out ${_imp_out}/bad_out)
import_bad_input(cli_import_unknown_landmark "lm_unknown\\.json: tip_of_the_nose: unknown landmark \\(expected one of: forehead, "
  ${_imp_bad}/sphere.glb --landmarks ${_imp_bad}/lm_unknown.json --level 1 --out ${_imp_out}/bad_out)
import_bad_input(cli_import_missing "no_such\\.glb: [^\n]*not found" ${_imp_bad}/no_such.glb --out ${_imp_out}/bad_out)

# ---- the ICT-FaceKit rig (../shared/data/external; absent: not registered, said at configure) ----
# Level 2 template (the smallest): import -> no bone or muscle through the outer skin, strict
# nesting, every outer-skin vertex in a tet, >= 80 % of the landmarks' tissue depths in their
# forensic ranges (21 of 26 measured); then a smile and jawOpen = 0.5 solve valid.
set(_ict ${PROJECT_SOURCE_DIR}/../shared/data/external/ict_facekit_arkit53.glb)
get_filename_component(_ict ${_ict} ABSOLUTE)
if(EXISTS ${_ict})
  set(_imp_ict ${_imp_out}/ict)
  softdeca_add_cli_test(NAME cli_import_ict ARGS import ${_ict} --level 2 --out ${_imp_ict}
    FRESH ${_imp_ict} SUMMARY ${_imp_ict}/summary.json
    SUMMARY_CHECKS "ok=true" "rig.skin.vertices=14062" "rig.shapes.mapped=51" "rig.parts.1.role=teeth" "rig.parts.2.role=eyeball" "rig.parts.3.role=eyeball"
      "intersections.skull_crosses_outer_skin=false" "intersections.muscles_cross_outer_skin=false"
      "intersections.outer_skin_vertices_outside_tets<1" "nesting.0.ok=true" "nesting.1.ok=true"
      "nesting.2.ok=true" "nesting.3.ok=true" "tissue_depth_mm.landmarks_in_range>20"
      "registration.final_mean_distance_mm<2" "fit.clearance.touches_skin=false"
    LABELS pipeline)
  set_tests_properties(cli_import_ict PROPERTIES FIXTURES_SETUP import_ict)
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/data/import_ict_scene.toml.in ${CMAKE_CURRENT_BINARY_DIR}/import_ict_scene.toml @ONLY)
  softdeca_add_cli_test(NAME cli_import_ict_simulate ARGS simulate ${CMAKE_CURRENT_BINARY_DIR}/import_ict_scene.toml
    --out ${_imp_out}/ict_simulate FRESH ${_imp_out}/ict_simulate SUMMARY ${_imp_out}/ict_simulate/summary.json
    SUMMARY_CHECKS "head.skin_vertices=14062" "frames.0.valid=true" "frames.0.inverted_tets=0" "frames.1.valid=true"
      "frames.1.inverted_tets=0"
    LABELS pipeline)
  set_tests_properties(cli_import_ict_simulate PROPERTIES FIXTURES_REQUIRED import_ict)
  # The linear rig of the imported model: the rig's own shapes, in its vertex order.
  softdeca_add_cli_test(NAME cli_import_ict_blendshapes ARGS blendshapes --model ${_imp_ict}
    --weights "jawOpen=0.5,mouthSmile_L=1" --out ${_imp_out}/ict_bs/smile.obj FRESH ${_imp_out}/ict_bs
    SUMMARY ${_imp_out}/ict_bs/summary.json SUMMARY_CHECKS "ok=true" "max_displacement_mm>10" LABELS pipeline)
  set_tests_properties(cli_import_ict_blendshapes PROPERTIES FIXTURES_REQUIRED import_ict)
  # A sweep over the imported model folder (identities.models): rows in the rig's topology.
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/data/import_ict_sweep.toml.in ${CMAKE_CURRENT_BINARY_DIR}/import_ict_sweep.toml @ONLY)
  softdeca_add_cli_test(NAME cli_import_ict_sweep ARGS sweep ${CMAKE_CURRENT_BINARY_DIR}/import_ict_sweep.toml
    --out ${_imp_out}/ict_sweep/results.h5 --cache-dir none FRESH ${_imp_out}/ict_sweep
    SUMMARY ${_imp_out}/ict_sweep/results.summary.json
    SUMMARY_CHECKS "samples_total=3" "status.done=3" "status.failed=0" "evaluator=fem"
    LABELS pipeline)
  set_tests_properties(cli_import_ict_sweep PROPERTIES FIXTURES_REQUIRED import_ict)
else()
  message(STATUS "cli_import_ict not registered: ${_ict} is absent")
endif()
