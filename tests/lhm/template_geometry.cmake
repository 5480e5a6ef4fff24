# lhm_template_geometry builds the whole template geometry (~13 s here): pipeline; lhm_wraps (~8 s): unit.
softdeca_add_test(NAME lhm_template_geometry SOURCES test_template_geometry.cpp LIBS softdeca_lhm
  LABELS pipeline TIMEOUT 600)
softdeca_add_test(NAME lhm_wraps SOURCES test_wraps.cpp LIBS softdeca_lhm LABELS unit TIMEOUT 600)
