softdeca_add_test(NAME fem_mesh_io SOURCES test_mesh_io.cpp LIBS softdeca_fem LABELS unit)
softdeca_add_test(NAME fem_parallel SOURCES test_parallel.cpp LIBS softdeca_fem LABELS unit verification RANKS 2)

# softdeca simulate on real third-party meshes (shared/data/external beside the repo): the scenes
# are configured into the build folder with the files' absolute paths; absent files, no test.
set(SOFTDECA_EXTERNAL_DATA ${PROJECT_SOURCE_DIR}/../shared/data/external)
get_filename_component(SOFTDECA_EXTERNAL_DATA ${SOFTDECA_EXTERNAL_DATA} ABSOLUTE)
foreach(_case cuubat:skfem_cuubat_v41_ascii.msh opensn_lzma:opensn_gmsh_all_tets_lzma_appended.vtu)
  string(REPLACE ":" ";" _p ${_case})
  list(GET _p 0 _name)
  list(GET _p 1 _mesh)
  if(EXISTS ${SOFTDECA_EXTERNAL_DATA}/${_mesh})
    configure_file(${CMAKE_CURRENT_SOURCE_DIR}/data/external_${_name}.toml.in
      ${CMAKE_CURRENT_BINARY_DIR}/external_${_name}.toml @ONLY)
    softdeca_add_cli_test(NAME fem_cli_simulate_external_${_name}
      ARGS simulate ${CMAKE_CURRENT_BINARY_DIR}/external_${_name}.toml
           --out ${PROJECT_BINARY_DIR}/tests/fem/cli_out/external_${_name} -snes_converged_reason
      REGEX "CONVERGED" LABELS verification)
  else()
    message(STATUS "fem_cli_simulate_external_${_name} not registered: ${SOFTDECA_EXTERNAL_DATA}/${_mesh} is absent")
  endif()
endforeach()
# A corrupt zlib block in a scene's VTU is bad input: exit 2 naming the file and the array.
softdeca_add_cli_test(NAME fem_cli_bad_vtu ARGS simulate ${PROJECT_SOURCE_DIR}/tests/fem/data/bad_vtu.toml
  --out ${PROJECT_BINARY_DIR}/tests/fem/cli_out/bad_vtu EXIT 2 REGEX "bad_zlib.vtu: Points: compressed block 0: zlib failed")
