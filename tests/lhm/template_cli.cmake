# softdeca template: a small template end to end, and bad options (exit 2, nothing written).
function(softdeca_template_cli_test name mode regex)
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:softdeca> "-DARGS=${ARGN}"
    -DMODE=${mode} "-DREGEX=${regex}" -DOUT=${CMAKE_CURRENT_BINARY_DIR}/${name}_out
    -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/run_template_cli.cmake)
  if(mode STREQUAL "good")
    set(_labels "cli;pipeline")
  else()
    set(_labels "cli;fault")  # bad options fail before any work: fast
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${_labels}" ENVIRONMENT "${SOFTDECA_MPI_ENV}" TIMEOUT 600)
endfunction()
softdeca_template_cli_test(cli_template_level2 good "" --level 2 --layers 1)
softdeca_template_cli_test(cli_template_bad_level_low bad "--level: [^\n]*expected[^\n]*1\\.\\.6" --level 0)
softdeca_template_cli_test(cli_template_bad_level_high bad "--level: [^\n]*expected[^\n]*1\\.\\.6" --level 7 --layers 2)
softdeca_template_cli_test(cli_template_bad_layers_low bad "--layers: [^\n]*expected[^\n]*1\\.\\.8" --layers 0)
softdeca_template_cli_test(cli_template_bad_layers_high bad "--layers: [^\n]*expected[^\n]*1\\.\\.8" --level 2 --layers 9)
softdeca_template_cli_test(cli_template_bad_level_text bad "Could not convert: --level = two" --level two)
