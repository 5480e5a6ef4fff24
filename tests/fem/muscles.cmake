softdeca_add_test(NAME fem_muscle_term SOURCES test_muscle_term.cpp LIBS softdeca_fem LABELS unit)
softdeca_add_test(NAME fem_activation SOURCES test_activation.cpp LIBS softdeca_fem LABELS unit)
softdeca_add_test(NAME fem_head_box SOURCES test_head_box.cpp LIBS softdeca_fem LABELS unit)
softdeca_add_test(NAME fem_head_sphere SOURCES test_head_sphere.cpp LIBS softdeca_fem LABELS unit)
