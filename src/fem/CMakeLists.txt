# softdeca_fem: materials, element kernels, assembly, PETSc SNES solve, effects, scenes.
file(GLOB SOFTDECA_FEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/materials/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/effects/*.cpp)
add_library(softdeca_fem ${SOFTDECA_FEM_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/fem_version.cpp)
target_link_libraries(softdeca_fem PUBLIC softdeca_core softdeca_lhm PkgConfig::PETSC MPI::MPI_CXX
  METIS::METIS PkgConfig::TOMLPP)
# The real third-party inputs beside the checkout (../shared/data/external), for defaults such as
# the benchmark's Live Link Face take; absent there, the commands say so and skip them.
get_filename_component(_softdeca_external ${PROJECT_SOURCE_DIR}/../shared/data/external ABSOLUTE)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/expression_set.cpp PROPERTIES
  COMPILE_DEFINITIONS SOFTDECA_EXTERNAL_DATA_DIR="${_softdeca_external}")
