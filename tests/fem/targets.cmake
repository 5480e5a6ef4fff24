# Shape targets: tissue-plausible stretch range, inverted pairs filled from neighbours, isochoric
# (det A = 1) targets (fem/activation.cpp, effects/muscles.cpp; docs/fem-head.md).
softdeca_add_test(NAME fem_targets SOURCES test_targets.cpp LIBS softdeca_fem LABELS unit)
