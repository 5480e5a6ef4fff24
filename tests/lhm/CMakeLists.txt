# tests of src/lhm (add with softdeca_add_test)
