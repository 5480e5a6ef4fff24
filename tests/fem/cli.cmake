# softdeca simulate: a plain-mesh scene runs; bad input exits 2 naming file and field.
set(_d ${PROJECT_SOURCE_DIR}/tests/fem/data)
set(_o ${PROJECT_BINARY_DIR}/tests/fem/cli_out)
softdeca_add_cli_test(NAME fem_cli_simulate_bar ARGS simulate ${PROJECT_SOURCE_DIR}/inputs/scenes/bar_stretch.toml --out ${_o}/bar -snes_converged_reason REGEX "CONVERGED" LABELS verification)
softdeca_add_cli_test(NAME fem_cli_simulate_gmsh ARGS simulate ${_d}/tet_gravity.toml --out ${_o}/tet REGEX "CONVERGED" LABELS verification)
foreach(_case E:material.youngs_kpa nu:material.poisson nan:material.youngs_kpa model:material.model
        set:dirichlet.1..set key:material.stiffness mesh:mesh.file region:materials.skin)
  string(REPLACE ":" ";" _p ${_case})
  list(GET _p 0 _name)
  list(GET _p 1 _field)
  softdeca_add_cli_test(NAME fem_cli_bad_${_name} ARGS simulate ${_d}/bad_${_name}.toml --out ${_o}/bad_${_name}
    EXIT 2 REGEX "bad_${_name}.toml: ${_field}")
endforeach()
softdeca_add_cli_test(NAME fem_cli_missing_scene ARGS simulate ${_d}/no_such_scene.toml --out ${_o}/missing EXIT 2 REGEX "no_such_scene.toml")
