softdeca_add_test(NAME lhm_icosphere SOURCES test_icosphere.cpp LIBS softdeca_lhm LABELS unit)
