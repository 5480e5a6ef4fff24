# Tests of src/train (softdeca train / eval): a tiny synthetic results file written by the test.
softdeca_add_test(NAME train_unit SOURCES test_train.cpp LIBS softdeca_train softdeca_sweep LABELS unit)
file(GLOB _fragments CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(_f IN LISTS _fragments)
  include(${_f})
endforeach()
