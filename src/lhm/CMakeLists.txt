# softdeca_lhm: template, wraps, tetrahedra, fitting, identities, blendshapes.
# Sources are globbed: a new file in this folder joins the library. CGAL-heavy code stays in few
# translation units (each costs ~25 s to compile).
file(GLOB SOFTDECA_LHM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(softdeca_lhm ${SOFTDECA_LHM_SOURCES})
target_link_libraries(softdeca_lhm PUBLIC softdeca_core PRIVATE CGAL::CGAL TinyGLTF::TinyGLTF)
