softdeca_add_test(NAME lhm_geometry SOURCES test_geometry.cpp LIBS softdeca_lhm LABELS unit)
