# Tests of the inference library (GoogleTest; labels infer, unit / pipeline). Registered in the
# superbuild's ctest too, since the superbuild adds src/infer as a subdirectory.
add_executable(test_infer test_infer.cpp test_animate.cpp)
target_link_libraries(test_infer PRIVATE softdeca::infer GTest::gtest_main)
target_compile_definitions(test_infer PRIVATE
  SOFTDECA_INFER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  $<$<TARGET_EXISTS:softdeca-animate>:SOFTDECA_ANIMATE_EXE="$<TARGET_FILE:softdeca-animate>">)
if(TARGET softdeca-animate)
  add_dependencies(test_infer softdeca-animate)
endif()
add_test(NAME infer_unit COMMAND test_infer)
set_tests_properties(infer_unit PROPERTIES LABELS "infer;unit" TIMEOUT 120)

# The library alone: a fresh configure of src/infer that may not find PETSc, MPI, HDF5, CGAL or
# libtorch, a check that no compile or link line names them, an install into a temporary prefix,
# and a tiny consumer project built against the installed package with find_package.
add_test(NAME infer_standalone_package
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/standalone -DCMAKE_COMMAND_PATH=${CMAKE_COMMAND}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/standalone_package.cmake)
set_tests_properties(infer_standalone_package PROPERTIES LABELS "infer;pipeline" TIMEOUT 600)
