# softdeca simulate: a Gmsh-mesh scene runs (the example scenes in inputs/scenes/ run in
# example_scenes.cmake); bad input exits 2 naming file, field and what was expected, and writes
# nothing.
set(_d ${PROJECT_SOURCE_DIR}/tests/fem/data)
set(_o ${PROJECT_BINARY_DIR}/tests/fem/cli_out)
# One tet of tet_v4.msh, its "bottom" face fixed, sagging under gravity; -snes_converged_reason
# makes PETSc print the reason (the argument itself is lower case, so it cannot match).
softdeca_add_cli_test(NAME fem_cli_simulate_gmsh ARGS simulate ${_d}/tet_gravity.toml --out ${_o}/tet -snes_converged_reason
  REGEX "converged due to CONVERGED_" FRESH ${_o}/tet SUMMARY ${_o}/tet/summary.json
  SUMMARY_CHECKS "converged=true" "valid=true" "tets=1" "max_displacement_mm>0" "reaction_force_N.bottom.1>0"
  LABELS verification)

# NAME@FIELD@what the message says after "FILE: FIELD: " (the program's own text, which no
# argument contains).
foreach(_case "E@material.youngs_kpa@[^\n]*expected[^\n]*(E > 0|youngs_kpa > 0)"
              "nu@material.poisson@[^\n]*expected -1 < (nu|poisson) < 0\\.5"
              "nan@material.youngs_kpa@[^\n]*nan[^\n]*expected[^\n]*(E > 0|youngs_kpa > 0)"
              "model@material.model@[^\n]*rubber[^\n]*expected[^\n]*stable-neo-hookean"
              "set@dirichlet[1].set@boundary set 'right_end' names nothing \\(sets: "
              "key@material.stiffness@unknown key \\(expected one of: "
              "mesh@mesh.file@mesh file '[^\n]*' does not exist"
              "region@materials.skin@no such region in the mesh \\(regions: ")
  string(REPLACE "@" ";" _p "${_case}")
  list(GET _p 0 _name)
  list(GET _p 1 _field)
  list(GET _p 2 _what)
  string(REGEX REPLACE "([.[])" "\\\\\\1" _field_re "${_field}")  # . and [ literally
  string(REPLACE "]" "\\]" _field_re "${_field_re}")
  softdeca_add_cli_test(NAME fem_cli_bad_${_name} ARGS simulate ${_d}/bad_${_name}.toml --out ${_o}/bad_${_name}
    EXIT 2 REGEX "bad_${_name}\\.toml: ${_field_re}: ${_what}" NO_OUTPUT ${_o}/bad_${_name})
endforeach()
softdeca_add_cli_test(NAME fem_cli_missing_scene ARGS simulate ${_d}/no_such_scene.toml --out ${_o}/missing
  EXIT 2 REGEX "no_such_scene\\.toml: scene file does not exist" NO_OUTPUT ${_o}/missing)

# Bad input aimed at an existing result folder leaves it byte for byte as it was.
softdeca_add_cli_test(NAME fem_cli_bad_input_keeps_results ARGS simulate ${_d}/bad_E.toml --out ${_o}/tet
  EXIT 2 REGEX "bad_E\\.toml: material\\.youngs_kpa: " UNCHANGED ${_o}/tet)
set_tests_properties(fem_cli_simulate_gmsh PROPERTIES FIXTURES_SETUP fem_cli_tet_results)
set_tests_properties(fem_cli_bad_input_keeps_results PROPERTIES FIXTURES_REQUIRED fem_cli_tet_results)
