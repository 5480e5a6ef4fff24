# Effect "contact" (fem/contact.hpp, effects/contact.cpp): distances, barrier, CCD and the
# assembler's node-set term against finite differences; two blocks pressed together.
softdeca_add_test(NAME fem_contact SOURCES test_contact.cpp LIBS softdeca_fem LABELS unit verification)
softdeca_add_cli_test(NAME cli_simulate_head_contact_bad_dhat
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/contact_bad_dhat.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_contact_bad_dhat
  EXIT 2 REGEX "contact_bad_dhat\\.toml: contact\\.dhat_mm: .*-0\\.5.*"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_contact_bad_dhat)
