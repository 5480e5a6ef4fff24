# ARKit names, RBF warp, glTF round trip, blendshapes, identities, fitting, CLI (lhm-rig).
softdeca_add_test(NAME lhm_arkit SOURCES test_arkit.cpp LIBS softdeca_lhm LABELS unit)
softdeca_add_test(NAME lhm_rbf SOURCES test_rbf.cpp LIBS softdeca_lhm LABELS unit)
softdeca_add_test(NAME lhm_gltf SOURCES test_gltf.cpp LIBS softdeca_lhm LABELS unit)
softdeca_add_test(NAME lhm_blendshapes SOURCES test_blendshapes.cpp LIBS softdeca_lhm LABELS unit TIMEOUT 600)
softdeca_add_test(NAME lhm_identity_fit SOURCES test_identity_fit.cpp LIBS softdeca_lhm LABELS unit pipeline TIMEOUT 900)

# ---- command line: bad input exits 2 and writes nothing ----
set(_rig_data ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(_rig_out ${PROJECT_BINARY_DIR}/test_out/rig)
function(rig_bad_input name out regex)
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:softdeca> "-DARGS=${ARGN}" "-DOUT=${out}"
    "-DREGEX=${regex}" -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/run_bad_input.cmake)
  set_tests_properties(${name} PROPERTIES LABELS "cli;fault" ENVIRONMENT "${SOFTDECA_MPI_ENV}" TIMEOUT 600)
endfunction()
rig_bad_input(cli_fit_nan ${_rig_out}/nan "nan_skin.obj" fit --skin ${_rig_data}/nan_skin.obj --out ${_rig_out}/nan)
rig_bad_input(cli_fit_open ${_rig_out}/open "open_skin.obj.*(manifold|boundary|closed|border)" fit --skin ${_rig_data}/open_skin.obj --out ${_rig_out}/open)
rig_bad_input(cli_fit_self_intersecting ${_rig_out}/self "self_intersecting.obj.*intersect" fit --skin ${_rig_data}/self_intersecting.obj --out ${_rig_out}/self)
rig_bad_input(cli_fit_missing ${_rig_out}/missing "no_such_skin.obj.*not found" fit --skin ${_rig_data}/no_such_skin.obj --out ${_rig_out}/missing)
rig_bad_input(cli_blendshapes_unknown ${_rig_out}/bs1 "did you mean 'jawOpen'" blendshapes --model ${_rig_out}/none --weights "jawOpn=0.5" --out ${_rig_out}/bs1/x.obj)
rig_bad_input(cli_blendshapes_range ${_rig_out}/bs2 "mouthSmileLeft.*expected 0..1" blendshapes --model ${_rig_out}/none --weights "mouthSmileLeft=1.2" --out ${_rig_out}/bs2/x.obj)
rig_bad_input(cli_blendshapes_nan ${_rig_out}/bs3 "not finite" blendshapes --model ${_rig_out}/none --weights "jawOpen=nan" --out ${_rig_out}/bs3/x.obj)
rig_bad_input(cli_blendshapes_no_model ${_rig_out}/bs4 "none" blendshapes --model ${_rig_out}/none --weights "jawOpen=0.5" --out ${_rig_out}/bs4/x.obj)
rig_bad_input(cli_identity_count ${_rig_out}/idc "--count" identity --count 0 --out ${_rig_out}/idc)

# ---- command line: a small template, then identity -> fit -> blendshapes on it ----
set(_tmpl ${_rig_out}/template)
add_test(NAME cli_rig_template COMMAND $<TARGET_FILE:softdeca> template --level 2 --layers 1 --out ${_tmpl})
set_tests_properties(cli_rig_template PROPERTIES FIXTURES_SETUP rig_template LABELS "cli;pipeline"
  ENVIRONMENT "${SOFTDECA_MPI_ENV}" TIMEOUT 900)
rig_bad_input(cli_fit_vertex_count ${_rig_out}/count "octahedron.obj.*6 vertices, the template has" fit
  --skin ${_rig_data}/octahedron.obj --template ${_tmpl} --out ${_rig_out}/count)
set_tests_properties(cli_fit_vertex_count PROPERTIES FIXTURES_REQUIRED rig_template)
add_test(NAME cli_rig_identity COMMAND $<TARGET_FILE:softdeca> identity --seed 3 --count 2 --model ${_tmpl} --out ${_rig_out}/ids)
set_tests_properties(cli_rig_identity PROPERTIES FIXTURES_REQUIRED rig_template FIXTURES_SETUP rig_ids
  LABELS "cli;pipeline" ENVIRONMENT "${SOFTDECA_MPI_ENV}" TIMEOUT 600)
add_test(NAME cli_rig_fit COMMAND $<TARGET_FILE:softdeca> fit --skin ${_rig_out}/ids/identity_001.obj --template ${_tmpl}
  --out ${_rig_out}/fit1)
set_tests_properties(cli_rig_fit PROPERTIES FIXTURES_REQUIRED "rig_template;rig_ids" FIXTURES_SETUP rig_fit
  LABELS "cli;pipeline" ENVIRONMENT "${SOFTDECA_MPI_ENV}" TIMEOUT 600)
add_test(NAME cli_rig_blendshapes COMMAND $<TARGET_FILE:softdeca> blendshapes --model ${_rig_out}/fit1
  --weights "jawOpen=0.6,mouthSmile_L=1,EyeBlinkRight=0.5" --out ${_rig_out}/bs/smile.obj)
set_tests_properties(cli_rig_blendshapes PROPERTIES FIXTURES_REQUIRED rig_fit LABELS "cli;pipeline"
  ENVIRONMENT "${SOFTDECA_MPI_ENV}" TIMEOUT 600)
