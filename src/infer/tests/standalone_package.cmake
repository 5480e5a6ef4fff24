# cmake -DSOURCE_DIR=src/infer -DWORK_DIR=dir -P standalone_package.cmake
# Configures, builds and installs the inference library on its own, with every simulator
# dependency hidden from find_package; fails when a compile or link line names one of them; then
# builds and runs tests/consumer against the installed package.
cmake_minimum_required(VERSION 3.20)
file(REMOVE_RECURSE ${WORK_DIR})
set(build ${WORK_DIR}/build)
set(prefix ${WORK_DIR}/prefix)

function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "${what}: ok")
endfunction()

set(hidden MPI PETSc PETSC HDF5 CGAL Torch METIS CLI11 nlohmann_json TinyGLTF GTest benchmark PkgConfig)
set(disable_args)
foreach(p IN LISTS hidden)
  list(APPEND disable_args -DCMAKE_DISABLE_FIND_PACKAGE_${p}=ON)
endforeach()

run_step("configure src/infer alone" ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${build}
  -DCMAKE_BUILD_TYPE=Release -DBUILD_SHARED_LIBS=ON -DCMAKE_EXPORT_COMPILE_COMMANDS=ON
  -DSOFTDECA_INFER_BUILD_TESTS=OFF -DSOFTDECA_INFER_BUILD_BENCH=OFF -DSOFTDECA_INFER_BUILD_EXAMPLES=OFF
  -DCMAKE_INSTALL_PREFIX=${prefix} ${disable_args})
run_step("build" ${CMAKE_COMMAND} --build ${build} -j2)

# No compile or link line may name a simulator dependency.
file(READ ${build}/compile_commands.json commands)
file(GLOB_RECURSE link_files ${build}/CMakeFiles/*/link.txt)
if(NOT link_files)
  message(FATAL_ERROR "no link.txt under ${build}/CMakeFiles (expected the shared library's link line)")
endif()
set(lines "${commands}")
foreach(f IN LISTS link_files)
  file(READ ${f} l)
  string(APPEND lines "\n${l}")
endforeach()
string(TOLOWER "${lines}" lines)
foreach(bad petsc openmpi libmpi "-lmpi" "mpi.h" "/mpi" hdf5 cgal torch metis)
  string(FIND "${lines}" "${bad}" at)
  if(at GREATER -1)
    message(FATAL_ERROR "the standalone build names '${bad}' in a compile or link line:\n${lines}")
  endif()
endforeach()
message(STATUS "compile and link lines name no PETSc/MPI/HDF5/CGAL/torch/METIS")

run_step("install" ${CMAKE_COMMAND} --install ${build})
foreach(f include/softdeca/infer/rig.hpp include/softdeca/infer/c_api.h
          include/softdeca/infer/model_file.hpp lib/cmake/softdeca_infer/softdeca_inferConfig.cmake
          lib/cmake/softdeca_infer/softdeca_inferConfigVersion.cmake)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "install did not write ${prefix}/${f}")
  endif()
endforeach()

run_step("configure the consumer with find_package(softdeca_infer)" ${CMAKE_COMMAND}
  -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/consumer -DCMAKE_BUILD_TYPE=Release
  -DCMAKE_PREFIX_PATH=${prefix} ${disable_args})
run_step("build the consumer" ${CMAKE_COMMAND} --build ${WORK_DIR}/consumer -j2)
execute_process(COMMAND ${WORK_DIR}/consumer/infer_consumer ${WORK_DIR}/tiny.sdm
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "consumer ok")
  message(FATAL_ERROR "the consumer failed (${rc}):\n${out}\n${err}")
endif()
message(STATUS "${out}")
