softdeca_add_test(NAME fem_muscle_term SOURCES test_muscle_term.cpp LIBS softdeca_fem LABELS unit)
softdeca_add_test(NAME fem_activation SOURCES test_activation.cpp LIBS softdeca_fem LABELS unit)
