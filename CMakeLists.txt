# softdeca superbuild: the simulator (src/core .. src/cli, mpi/) and, as a subproject that also
# builds on its own, the inference library (src/infer, Eigen only).
cmake_minimum_required(VERSION 3.20)
project(softdeca VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/src/cmake)

option(SOFTDECA_BUILD_TESTS "Build the ctest suite" ON)
option(SOFTDECA_BUILD_BENCH "Build the Google Benchmark programs" ON)

# ---- dependencies (all Debian 12 packages; jobs/setup.sh installs them) ----
find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET PETSc>=3.18)
set(HDF5_PREFER_PARALLEL ON)
find_package(HDF5 REQUIRED COMPONENTS C)
if(NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "parallel HDF5 required; found a serial one (install libhdf5-openmpi-dev)")
endif()
find_package(METIS REQUIRED)
find_package(CGAL REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(TinyGLTF REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

# HDF5 as one imported target
add_library(softdeca_hdf5 INTERFACE)
target_include_directories(softdeca_hdf5 INTERFACE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(softdeca_hdf5 INTERFACE ${HDF5_C_LIBRARIES} MPI::MPI_C)
target_compile_definitions(softdeca_hdf5 INTERFACE ${HDF5_C_DEFINITIONS})

# CGAL's default flags: keep exact predicates fast in Release.
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)

if(SOFTDECA_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

# ---- stages: one folder each, data flows one way ----
add_subdirectory(src/core)
add_subdirectory(src/lhm)
add_subdirectory(src/fem)
add_subdirectory(src/sweep)
add_subdirectory(mpi)
add_subdirectory(src/infer)  # Eigen only, no simulator target; its tests: labels infer, unit
add_subdirectory(src/train)
add_subdirectory(src/cli)

if(SOFTDECA_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(SOFTDECA_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(tests/bench)
  endif()
endif()
