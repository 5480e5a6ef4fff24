# softdeca_mpi: the MPI-parallel sweep driver (rank groups, work distribution, parallel HDF5
# writer, signal handling).
file(GLOB SOFTDECA_MPI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(softdeca_mpi ${SOFTDECA_MPI_SOURCES})
target_include_directories(softdeca_mpi PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(softdeca_mpi PUBLIC softdeca_core softdeca_sweep softdeca_fem MPI::MPI_CXX softdeca_hdf5 CLI11::CLI11)
