# tests of src/fem (add with softdeca_add_test)
