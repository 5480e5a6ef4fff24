# Expression sequences: Live Link Face takes, keyed sequences, XDMF and glb animation outputs.
softdeca_add_test(NAME fem_sequence SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_sequence.cpp
  LIBS softdeca_fem softdeca_lhm TinyGLTF::TinyGLTF LABELS unit)
