# Skull constraints on the template (level 3, one layer): the wrap under the lips is freed.
softdeca_add_test(NAME fem_lip_release SOURCES test_lip_release.cpp LIBS softdeca_fem LABELS unit TIMEOUT 120)
# The jaw's share across the cranium/mandible seam (seam_metric, seam_band) on the template (level 3, one layer).
softdeca_add_test(NAME fem_skull_constraints SOURCES test_skull_constraints.cpp LIBS softdeca_fem LABELS unit TIMEOUT 120)
