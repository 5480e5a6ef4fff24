# softdeca inference library: loads a trained model (.sdm) and evaluates the corrected blendshape
# rig per frame. Depends on Eigen only; builds on its own
#   cmake -S src/infer -B build-infer && cmake --build build-infer
# or as part of the softdeca superbuild (add_subdirectory(src/infer)), where its tests follow
# SOFTDECA_BUILD_TESTS.
# Benchmark (not run by ctest): bench_infer --benchmark_out=infer.json --benchmark_out_format=json
cmake_minimum_required(VERSION 3.20)
project(softdeca_infer VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)  # configured on its own
  set(_infer_default_tests ON)
else()
  set(_infer_default_tests ${SOFTDECA_BUILD_TESTS})
endif()
option(SOFTDECA_INFER_BUILD_TESTS "Build the inference library's tests" ${_infer_default_tests})
option(SOFTDECA_INFER_BUILD_EXAMPLES "Build softdeca-animate" ON)
option(SOFTDECA_INFER_BUILD_BENCH "Build the inference benchmark (needs Google Benchmark)" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

add_library(softdeca_infer
  src/model_file.cpp
  src/rig.cpp
  src/fused.cpp
  src/c_api.cpp
  src/json.cpp)
add_library(softdeca::infer ALIAS softdeca_infer)
set_target_properties(softdeca_infer PROPERTIES POSITION_INDEPENDENT_CODE ON
  EXPORT_NAME infer VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_compile_features(softdeca_infer PUBLIC cxx_std_17)
target_include_directories(softdeca_infer PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(softdeca_infer PUBLIC Eigen3::Eigen)

# ---- install: headers, library, CMake package (find_package(softdeca_infer) -> softdeca::infer)
set(SOFTDECA_INFER_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/softdeca_infer)
install(TARGETS softdeca_infer EXPORT softdeca_inferTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/softdeca DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT softdeca_inferTargets NAMESPACE softdeca:: DESTINATION ${SOFTDECA_INFER_CMAKE_DIR})
configure_package_config_file(cmake/softdeca_inferConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/softdeca_inferConfig.cmake INSTALL_DESTINATION ${SOFTDECA_INFER_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/softdeca_inferConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/softdeca_inferConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/softdeca_inferConfigVersion.cmake DESTINATION ${SOFTDECA_INFER_CMAKE_DIR})

if(SOFTDECA_INFER_BUILD_EXAMPLES)
  add_executable(softdeca-animate examples/animate_csv.cpp)
  target_link_libraries(softdeca-animate PRIVATE softdeca::infer)
  install(TARGETS softdeca-animate RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

if(SOFTDECA_INFER_BUILD_TESTS)
  find_package(GTest QUIET)
  if(GTest_FOUND OR TARGET GTest::gtest_main)
    enable_testing()
    add_subdirectory(tests)
  else()
    message(STATUS "softdeca_infer: GoogleTest not found, tests not built")
  endif()
endif()

if(SOFTDECA_INFER_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_executable(bench_infer bench/bench_infer.cpp)
    target_link_libraries(bench_infer PRIVATE softdeca::infer benchmark::benchmark)
  endif()
endif()
