# Every documented example scene (inputs/scenes/*.toml) runs through `softdeca simulate`: exit 0
# and a converged, valid summary.json, plus the figures that scene is about. A scene added to
# inputs/scenes/ gets the converged/valid test automatically; add its own checks below.
set(_scene_out ${CMAKE_CURRENT_BINARY_DIR}/example_scenes)
file(MAKE_DIRECTORY ${_scene_out})

# bar_stretch: the far end pulled 6 mm along +x, so the largest displacement is at least 6 mm and
# the support at xmax pulls the bar along +x while the one at xmin holds it back (-x).
set(_checks_bar_stretch "max_displacement_mm>5.99" "reaction_force_N.xmax.0>0" "reaction_force_N.xmin.0<0"
    "inverted_tets=0")
set(_options_bar_stretch -snes_converged_reason)
set(_regex_bar_stretch "converged due to CONVERGED_")
set(_labels_bar_stretch verification)
# demo: the level-4 template, jaw half open and smiling (docs/fem-head.md measured a rig share of
# 0.90 and min det F 0.13; the first run also builds the template and its activation into the
# scene's cache folder, below the test's working directory).
set(_checks_demo "inverted_tets=0" "min_det_F>0" "rig_share>0.5" "mean_distance_to_linear_mm<1.5")
set(_options_demo -snes_converged_reason)
set(_regex_demo "frame [A-Za-z0-9_]+: CONVERGED_")
set(_labels_demo pipeline)

file(GLOB _scenes CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/inputs/scenes/*.toml)
foreach(_scene IN LISTS _scenes)
  get_filename_component(_n ${_scene} NAME_WE)
  if(NOT DEFINED _labels_${_n})
    set(_labels_${_n} pipeline)  # unknown cost: treat a new scene as slow
  endif()
  softdeca_add_cli_test(NAME example_scene_${_n}
    ARGS simulate ${_scene} --out ${_scene_out}/${_n} ${_options_${_n}}
    REGEX "${_regex_${_n}}"
    FRESH ${_scene_out}/${_n} SUMMARY ${_scene_out}/${_n}/summary.json
    SUMMARY_CHECKS "converged=true" "valid=true" ${_checks_${_n}}
    LABELS ${_labels_${_n}})
  set_tests_properties(example_scene_${_n} PROPERTIES WORKING_DIRECTORY ${_scene_out})
endforeach()
