# The template cache key: a model.h5 whose stored key differs from this build's is not used.
softdeca_add_test(NAME lhm_template_key SOURCES test_template_key.cpp LIBS softdeca_lhm LABELS unit)
