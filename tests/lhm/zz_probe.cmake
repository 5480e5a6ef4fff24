add_executable(tmpl_probe tmpl_probe.cpp)
target_link_libraries(tmpl_probe PRIVATE softdeca_lhm)
