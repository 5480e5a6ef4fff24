# ARKit names, RBF warp, glTF round trip, blendshapes, identities, fitting, CLI (lhm-rig).
softdeca_add_test(NAME lhm_arkit SOURCES test_arkit.cpp LIBS softdeca_lhm LABELS unit)
softdeca_add_test(NAME lhm_rbf SOURCES test_rbf.cpp LIBS softdeca_lhm LABELS unit)
softdeca_add_test(NAME lhm_gltf SOURCES test_gltf.cpp LIBS softdeca_lhm LABELS unit)
# lhm_blendshapes builds the rigged template (~11 s here): pipeline.
softdeca_add_test(NAME lhm_blendshapes SOURCES test_blendshapes.cpp LIBS softdeca_lhm LABELS pipeline TIMEOUT 600)
softdeca_add_test(NAME lhm_identity_fit SOURCES test_identity_fit.cpp LIBS softdeca_lhm LABELS pipeline TIMEOUT 900)

# ---- command line: bad input exits 2, says what was expected and writes nothing ----
# (regexes require the program's own text: the arguments' paths and names are echoed)
set(_rig_data ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(_rig_out ${PROJECT_BINARY_DIR}/test_out/rig)
function(rig_bad_input name out regex)
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:softdeca> "-DARGS=${ARGN}" "-DOUT=${out}"
    "-DREGEX=${regex}" -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/run_bad_input.cmake)
  set_tests_properties(${name} PROPERTIES LABELS "cli;fault;badinput" ENVIRONMENT "${SOFTDECA_MPI_ENV}" TIMEOUT 600)
endfunction()
rig_bad_input(cli_fit_nan ${_rig_out}/nan "nan_skin\\.obj: [^\n]*\\(expected " fit --skin ${_rig_data}/nan_skin.obj --out ${_rig_out}/nan)
rig_bad_input(cli_fit_open ${_rig_out}/open "open_skin\\.obj: [^\n]*(manifold|boundary|closed|border)[^\n]*\\(expected " fit --skin ${_rig_data}/open_skin.obj --out ${_rig_out}/open)
rig_bad_input(cli_fit_self_intersecting ${_rig_out}/self "self_intersecting\\.obj: [^\n]*faces intersect \\(expected " fit --skin ${_rig_data}/self_intersecting.obj --out ${_rig_out}/self)
rig_bad_input(cli_fit_missing ${_rig_out}/missing "no_such_skin\\.obj: [^\n]*not found" fit --skin ${_rig_data}/no_such_skin.obj --out ${_rig_out}/missing)
rig_bad_input(cli_blendshapes_unknown ${_rig_out}/bs1 "--weights: [^\n]*'jawOpn' \\(did you mean 'jawOpen'\\?" blendshapes --model ${_rig_out}/none --weights "jawOpn=0.5" --out ${_rig_out}/bs1/x.obj)
rig_bad_input(cli_blendshapes_range ${_rig_out}/bs2 "--weights: [^\n]*'mouthSmileLeft' is 1\\.2 \\(expected 0\\.\\.1\\)" blendshapes --model ${_rig_out}/none --weights "mouthSmileLeft=1.2" --out ${_rig_out}/bs2/x.obj)
rig_bad_input(cli_blendshapes_nan ${_rig_out}/bs3 "--weights: [^\n]*'jawOpen' is not finite[^\n]*\\(expected 0\\.\\.1\\)" blendshapes --model ${_rig_out}/none --weights "jawOpen=nan" --out ${_rig_out}/bs3/x.obj)
rig_bad_input(cli_blendshapes_no_model ${_rig_out}/bs4 "none/model\\.h5: [^\n]*no layered head model" blendshapes --model ${_rig_out}/none --weights "jawOpen=0.5" --out ${_rig_out}/bs4/x.obj)
rig_bad_input(cli_identity_count ${_rig_out}/idc "--count: [^\n]*expected[^\n]* 1\\.\\." identity --count 0 --out ${_rig_out}/idc)

# ---- command line: a small template, then identity -> fit -> blendshapes on it ----
set(_tmpl ${_rig_out}/template)
softdeca_add_cli_test(NAME cli_rig_template ARGS template --level 2 --layers 1 --out ${_tmpl}
  FRESH ${_tmpl} SUMMARY ${_tmpl}/summary.json SUMMARY_CHECKS "ok=true" "options.level=2" "options.layers=1"
  LABELS pipeline)
set_tests_properties(cli_rig_template PROPERTIES FIXTURES_SETUP rig_template TIMEOUT 900)
rig_bad_input(cli_fit_vertex_count ${_rig_out}/count "octahedron\\.obj: [^\n]*6 vertices, the template has [0-9]+" fit
  --skin ${_rig_data}/octahedron.obj --template ${_tmpl} --out ${_rig_out}/count)
set_tests_properties(cli_fit_vertex_count PROPERTIES FIXTURES_REQUIRED rig_template)
softdeca_add_cli_test(NAME cli_rig_identity ARGS identity --seed 3 --count 2 --model ${_tmpl} --out ${_rig_out}/ids
  FRESH ${_rig_out}/ids SUMMARY ${_rig_out}/ids/summary.json SUMMARY_CHECKS "ok=true" "seed=3" "count=2"
  LABELS pipeline)
set_tests_properties(cli_rig_identity PROPERTIES FIXTURES_REQUIRED rig_template FIXTURES_SETUP rig_ids)
softdeca_add_cli_test(NAME cli_rig_fit ARGS fit --skin ${_rig_out}/ids/identity_001.obj --template ${_tmpl}
  --out ${_rig_out}/fit1 FRESH ${_rig_out}/fit1 SUMMARY ${_rig_out}/fit1/summary.json SUMMARY_CHECKS "ok=true"
  LABELS pipeline)
set_tests_properties(cli_rig_fit PROPERTIES FIXTURES_REQUIRED "rig_template;rig_ids" FIXTURES_SETUP rig_fit)
softdeca_add_cli_test(NAME cli_rig_blendshapes ARGS blendshapes --model ${_rig_out}/fit1
  --weights "jawOpen=0.6,mouthSmile_L=1,EyeBlinkRight=0.5" --out ${_rig_out}/bs/smile.obj
  FRESH ${_rig_out}/bs SUMMARY ${_rig_out}/bs/summary.json SUMMARY_CHECKS "ok=true" LABELS pipeline)
set_tests_properties(cli_rig_blendshapes PROPERTIES FIXTURES_REQUIRED rig_fit)
