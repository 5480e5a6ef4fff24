# Label stability: the quick hard cases of fem/stability.hpp (docs/stability.md) on the template
# at level 3, one layer per tissue; the full set at production resolution is `softdeca study
# stability`.
softdeca_add_test(NAME fem_stability SOURCES test_stability.cpp LIBS softdeca_fem LABELS stability TIMEOUT 300)
# The study command: bad options exit 2 and write nothing; the quick set through the CLI.
softdeca_add_cli_test(NAME cli_study_stability_bad_level
  ARGS study stability --out ${CMAKE_CURRENT_BINARY_DIR}/out_study_bad --level 9
  EXIT 2 REGEX "--level: got 9, expected level in 1\\.\\.6"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_study_bad)
softdeca_add_cli_test(NAME cli_study_stability_quick
  ARGS study stability --out ${CMAKE_CURRENT_BINARY_DIR}/out_study_quick --level 2 --layers 1 --quick
  EXIT 0 REGEX "study stability: 9/9 ok" LABELS stability
  FRESH ${CMAKE_CURRENT_BINARY_DIR}/out_study_quick SUMMARY ${CMAKE_CURRENT_BINARY_DIR}/out_study_quick/summary.json
  SUMMARY_CHECKS "study=stability" "cases_total=9" "cases_ok=9" "cases.0.name=all_52" "cases.0.newton_iterations>0")
