# tests of src/sweep (add with softdeca_add_test)
