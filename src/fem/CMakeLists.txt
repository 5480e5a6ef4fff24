# softdeca_fem: materials, element kernels, assembly, PETSc SNES solve, effects, scenes.
file(GLOB SOFTDECA_FEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/materials/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/effects/*.cpp)
add_library(softdeca_fem ${SOFTDECA_FEM_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/fem_version.cpp)
target_link_libraries(softdeca_fem PUBLIC softdeca_core softdeca_lhm PkgConfig::PETSC MPI::MPI_CXX
  METIS::METIS PkgConfig::TOMLPP)
