# Effect "contact" (fem/contact.hpp, effects/contact.cpp): distances, barrier, CCD and the
# assembler's node-set term against finite differences; two blocks pressed together.
softdeca_add_test(NAME fem_contact SOURCES test_contact.cpp LIBS softdeca_fem LABELS unit verification)
softdeca_add_cli_test(NAME cli_simulate_head_contact_bad_dhat
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/contact_bad_dhat.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_contact_bad_dhat
  EXIT 2 REGEX "contact_bad_dhat\\.toml: contact\\.dhat_mm: .*-0\\.5.*"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_contact_bad_dhat)
softdeca_add_cli_test(NAME cli_simulate_head_contact_bad_teeth
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/contact_bad_teeth.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_contact_bad_teeth
  EXIT 2 REGEX "contact_bad_teeth\\.toml: contact\\.teeth: expected true or false"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_contact_bad_teeth)
softdeca_add_cli_test(NAME cli_simulate_head_contact_bad_eyelids
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/contact_bad_eyelids.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_contact_bad_eyelids
  EXIT 2 REGEX "contact_bad_eyelids\\.toml: contact\\.eyelids: expected true or false"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_contact_bad_eyelids)
# Example scene inputs/scenes/contact.toml (run by example_scenes.cmake, included after this
# fragment): mouthClose at 1 at level 3, one layer, mouth cut. The linear rig's lips intersect
# (CGAL, face pairs of the lip region), the FEM skin's do not, with and without the detail layer;
# the barrier was active. With teeth = true no lip vertex ends inside the teeth (the detail layer
# put one there, its detail is dropped). About 35 s with a fresh template cache.
set(_checks_contact "frames.0.lip_self_intersections.linear>0" "frames.0.lip_self_intersections.embedded=0"
    "frames.0.lip_self_intersections.skin=0" "effects.contact.active_pairs_max>0" "inverted_tets=0"
    "effects.contact.teeth=true" "effects.contact.teeth_inside.0.lip_skin=0" "effects.contact.teeth_inside.0.lip_embedded=0"
    "effects.contact.obstacle.faces>0")
softdeca_add_cli_test(NAME cli_simulate_head_contact_no_mouth_cut
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/contact_no_mouth_cut.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_contact_no_mouth_cut
  EXIT 2 REGEX "contact_no_mouth_cut\\.toml: head\\.mouth_cut: effect 'contact' needs the upper and lower lip in different tets"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_contact_no_mouth_cut)
# The lower teeth follow the jaw (tests/fem/scenes/contact_teeth_jaw.toml, jawForward = 1 at level
# 3): the moved teeth are the obstacle and no lip vertex ends inside them. The rest continuation
# keeps every tooth pair beyond dhat (the lips move with the jaw; with -softdeca_partial_warm_steps 0
# too): the active tooth pairs this test checked came from the partial warm start's checks that put
# the teeth at the full motion with the mandible at beta (fixed: HeadProblem::jaw_fraction).
# Shares the example scenes' template cache (their folder, after example_scene_contact).
softdeca_add_cli_test(NAME cli_simulate_head_contact_teeth_jaw
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/contact_teeth_jaw.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_contact_teeth_jaw
  FRESH ${CMAKE_CURRENT_BINARY_DIR}/out_contact_teeth_jaw SUMMARY ${CMAKE_CURRENT_BINARY_DIR}/out_contact_teeth_jaw/summary.json
  SUMMARY_CHECKS "converged=true" "valid=true" "effects.contact.teeth=true" "effects.contact.obstacle.faces>0"
                 "effects.contact.teeth_inside.0.lip_embedded=0" "effects.contact.teeth_inside.0.lip_skin=0"
                 "frames.0.lip_self_intersections.embedded=0"
                 "intersection_checks.lips=true" "intersection_checks.eyelids=false" "linear_fat_volume=false"
  LABELS pipeline)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/example_scenes)
set_tests_properties(cli_simulate_head_contact_teeth_jaw PROPERTIES WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/example_scenes
                     DEPENDS example_scene_contact)
# The eyelids (tests/fem/scenes/contact_eyelids.toml: eyeBlink and eyeSquint, both sides, at 1,
# level 3, [contact] eyelids = true): the linear rig's lid faces cross (CGAL), the FEM skin's do
# not, embedded or with the detail layer (whose crossings in the upper lid's crease it removes).
# About 4 s with the example scenes' template cache (their folder, after example_scene_contact).
softdeca_add_cli_test(NAME cli_simulate_head_contact_eyelids
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/contact_eyelids.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_contact_eyelids
  FRESH ${CMAKE_CURRENT_BINARY_DIR}/out_contact_eyelids SUMMARY ${CMAKE_CURRENT_BINARY_DIR}/out_contact_eyelids/summary.json
  SUMMARY_CHECKS "converged=true" "valid=true" "effects.contact.eyelids=true" "frames.0.eyelid_self_intersections.linear>0"
                 "frames.0.eyelid_self_intersections.embedded=0" "frames.0.eyelid_self_intersections.skin=0"
                 "effects.contact.eyelid_surface.faces>0" "intersection_checks.eyelids=true"
  LABELS pipeline)
set_tests_properties(cli_simulate_head_contact_eyelids PROPERTIES WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/example_scenes
                     DEPENDS example_scene_contact)
