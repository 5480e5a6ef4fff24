softdeca_add_test(NAME fem_materials SOURCES test_materials.cpp LIBS softdeca_fem LABELS unit verification)
