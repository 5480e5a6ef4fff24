# softdeca_sweep: sweep spec, sampling, results schema, the production sample evaluator (LHM fit +
# head FEM, fem_evaluator.cpp). No MPI scheduling here: see mpi/.
file(GLOB SOFTDECA_SWEEP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(softdeca_sweep ${SOFTDECA_SWEEP_SOURCES})
target_link_libraries(softdeca_sweep PUBLIC softdeca_core softdeca_fem softdeca_lhm PkgConfig::TOMLPP)
