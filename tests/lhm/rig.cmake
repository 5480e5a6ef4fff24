# ARKit names, RBF warp, glTF round trip (lhm-rig).
softdeca_add_test(NAME lhm_arkit SOURCES test_arkit.cpp LIBS softdeca_lhm LABELS unit)
softdeca_add_test(NAME lhm_rbf SOURCES test_rbf.cpp LIBS softdeca_lhm LABELS unit)
softdeca_add_test(NAME lhm_gltf SOURCES test_gltf.cpp LIBS softdeca_lhm LABELS unit)
