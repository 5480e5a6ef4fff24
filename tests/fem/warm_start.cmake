# Issue 9: warm start, sequence start, skin detail layer, node extensions in the activation cache
# (sphere test head, level 2).
softdeca_add_test(NAME fem_warm_start SOURCES test_warm_start.cpp LIBS softdeca_fem LABELS unit verification)
