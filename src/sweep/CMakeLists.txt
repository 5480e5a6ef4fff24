# softdeca_sweep: sweep spec, sampling, results schema, checkpoints (no MPI scheduling: see mpi/).
file(GLOB SOFTDECA_SWEEP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(softdeca_sweep ${SOFTDECA_SWEEP_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/sweep_version.cpp)
target_link_libraries(softdeca_sweep PUBLIC softdeca_core softdeca_fem PkgConfig::TOMLPP)
