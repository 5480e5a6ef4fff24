# softdeca_lhm: template, wraps, tetrahedra, fitting, identities, blendshapes.
# Sources are globbed: a new file in this folder joins the library. CGAL-heavy code stays in few
# translation units (each costs ~25 s to compile).
file(GLOB SOFTDECA_LHM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(softdeca_lhm ${SOFTDECA_LHM_SOURCES})
target_link_libraries(softdeca_lhm PUBLIC softdeca_core PRIVATE CGAL::CGAL TinyGLTF::TinyGLTF)

# The template cache key (template_key.hpp) carries a hash of this folder's sources, so a cache
# written by another template generator is rebuilt even where kTemplateVersion was not bumped.
file(GLOB SOFTDECA_LHM_HASHED CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
set(_lhm_sources_hash ${CMAKE_CURRENT_BINARY_DIR}/generated/lhm/generator_sources_hash.hpp)
string(JOIN "|" _lhm_hashed_files ${SOFTDECA_LHM_HASHED})  # one shell word: '|' separates the files
add_custom_command(OUTPUT ${_lhm_sources_hash}
  COMMAND ${CMAKE_COMMAND} -DOUT=${_lhm_sources_hash} -DFILES=${_lhm_hashed_files} -P ${CMAKE_CURRENT_SOURCE_DIR}/hash_sources.cmake
  DEPENDS ${SOFTDECA_LHM_HASHED} ${CMAKE_CURRENT_SOURCE_DIR}/hash_sources.cmake
  COMMENT "Hashing src/lhm for the template cache key" VERBATIM)
target_sources(softdeca_lhm PRIVATE ${_lhm_sources_hash})
target_include_directories(softdeca_lhm PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
