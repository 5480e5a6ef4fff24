# Skull constraints on the template (level 3, one layer): the wrap under the lips is freed.
softdeca_add_test(NAME fem_lip_release SOURCES test_lip_release.cpp LIBS softdeca_fem LABELS unit TIMEOUT 120)
