softdeca_add_test(NAME lhm_tet_layers SOURCES test_tet_layers.cpp LIBS softdeca_lhm LABELS unit)
