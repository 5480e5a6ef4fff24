softdeca_add_test(NAME lhm_template_geometry SOURCES test_template_geometry.cpp LIBS softdeca_lhm
  LABELS unit TIMEOUT 600)
softdeca_add_test(NAME lhm_wraps SOURCES test_wraps.cpp LIBS softdeca_lhm LABELS unit TIMEOUT 600)
