softdeca_add_test(NAME lhm_template SOURCES test_template.cpp LIBS softdeca_lhm LABELS pipeline)
