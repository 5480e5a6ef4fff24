# Tests of core: each *.cmake fragment here registers its tests (softdeca_add_test / _cli_test),
# so parallel work adds files instead of editing one list.
file(GLOB _fragments CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(_f IN LISTS _fragments)
  include(${_f})
endforeach()
