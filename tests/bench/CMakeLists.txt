# Google Benchmark programs (not run by ctest): build with the rest, run by hand or from
# scripts. Each writes its figures with --benchmark_out=FILE.json. Accuracy against time of the
# head FEM: softdeca study accuracy (docs/accuracy-cost.md).
# softdeca_add_bench(NAME n SOURCES ... LIBS ...)
function(softdeca_add_bench)
  cmake_parse_arguments(B "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${B_NAME} ${B_SOURCES})
  target_link_libraries(${B_NAME} PRIVATE benchmark::benchmark ${B_LIBS})
  target_include_directories(${B_NAME} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endfunction()
softdeca_add_bench(NAME bench_template SOURCES bench_template.cpp LIBS softdeca_lhm)
softdeca_add_bench(NAME bench_fem SOURCES bench_fem.cpp LIBS softdeca_fem)
softdeca_add_bench(NAME bench_template_geometry SOURCES bench_template_geometry.cpp LIBS softdeca_lhm)
softdeca_add_bench(NAME bench_fit SOURCES bench_fit.cpp LIBS softdeca_lhm)
