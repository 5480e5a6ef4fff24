# The `softdeca` command. Each subcommand is one cmd_*.cpp file, listed in commands.cpp.
file(GLOB SOFTDECA_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(softdeca main.cpp commands.cpp ${SOFTDECA_CMD_SOURCES})
target_link_libraries(softdeca PRIVATE softdeca_core softdeca_lhm softdeca_fem softdeca_sweep
  softdeca_mpi softdeca_train softdeca::infer CLI11::CLI11 MPI::MPI_CXX)
install(TARGETS softdeca RUNTIME DESTINATION bin)
# softdeca study accuracy draws accuracy.png with this script (when /usr/bin/python3 has matplotlib).
target_compile_definitions(softdeca PRIVATE SOFTDECA_ACCURACY_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/jobs/plot_accuracy.py")
