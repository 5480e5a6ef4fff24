# ctest label `badinput`: malformed inputs across every kind of file softdeca reads (meshes,
# including real third-party binary Gmsh and compressed VTU files, head scenes, sweep specs, Live
# Link Face CSV takes, model folders, results files for restart, inference-library models). Each
# case must exit 2 with a message that names the file and the field (REGEX: the program's own
# words), and leave the earlier result it was aimed at byte for byte as it was (UNCHANGED: the
# folder or file is hashed before and after the run).
#
# The inputs are written at test time by make_inputs.py (fixture badinput_inputs) as small,
# precise corruptions of the real files in ../shared/data/external and of the project's own
# inputs; a case built on an absent external file is not registered (a message says so).
set(_ext ${PROJECT_SOURCE_DIR}/../shared/data/external)
set(_b ${CMAKE_CURRENT_BINARY_DIR})
set(_in ${_b}/in)
set(_prev ${_b}/prev)

find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME badinput_make_inputs
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/make_inputs.py ${_ext} ${PROJECT_SOURCE_DIR} ${_b})
set_tests_properties(badinput_make_inputs PROPERTIES FIXTURES_SETUP badinput_inputs LABELS "badinput;unit")

# badinput_case(NAME n [EXE target] ARGS ... REGEX r KEEP path... [NO_OUTPUT path...] [NEEDS external-file])
#   KEEP       files/folders that must be byte for byte the same after the run (the earlier result
#              the output was aimed at; the input itself where a command could rewrite it)
#   NO_OUTPUT  paths that must not exist after the run (an output that did not exist before)
function(badinput_case)
  cmake_parse_arguments(T "" "NAME;EXE;REGEX;NEEDS" "ARGS;KEEP;NO_OUTPUT" ${ARGN})
  if(T_NEEDS AND NOT EXISTS ${_ext}/${T_NEEDS})
    message(STATUS "badinput_${T_NAME} not registered: ${_ext}/${T_NEEDS} is absent")
    return()
  endif()
  if(NOT T_EXE)
    set(T_EXE softdeca)
  endif()
  add_test(NAME badinput_${T_NAME} COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:${T_EXE}> "-DARGS=${T_ARGS}"
    -DEXPECT_EXIT=2 "-DREGEX=${T_REGEX}" "-DUNCHANGED=${T_KEEP}" "-DNO_OUTPUT=${T_NO_OUTPUT}" -P ${PROJECT_SOURCE_DIR}/tests/run_cli.cmake)
  set_tests_properties(badinput_${T_NAME} PROPERTIES LABELS "badinput;fault;cli" FIXTURES_REQUIRED badinput_inputs
    ENVIRONMENT "${SOFTDECA_MPI_ENV}" TIMEOUT 120)
endfunction()

# ---- meshes: softdeca simulate on a mesh scene, --out an earlier result ------------------------
set(_sim ${_prev}/simulate)
foreach(_case
    "gmsh41_binary_truncated@opensn_inclusions_v41_binary.msh@gmsh41_binary_truncated\\.msh: [^\n]*file ends inside binary data"
    "gmsh41_binary_no_endnodes@opensn_inclusions_v41_binary.msh@gmsh41_binary_no_endnodes\\.msh: \\$Nodes: [^\n]*EndNodez[^\n]*expected \\$EndNodes"
    "gmsh41_ascii_nan@opensn_inclusions_v41_ascii.msh@gmsh41_ascii_nan\\.msh: \\$Nodes coordinate: [^\n]*not a number"
    "gmsh41_ascii_version@opensn_inclusions_v41_ascii.msh@gmsh41_ascii_version\\.msh: [^\n]*5\\.0[^\n]*(2\\.2|4\\.1)"
    "gmsh22_node_out_of_range@opensn_inclusions_v22_ascii.msh@gmsh22_node_out_of_range\\.msh: [^\n]*99999999"
    "vtu_lzma_corrupt_block@opensn_gmsh_all_tets_lzma_appended.vtu@vtu_lzma_corrupt_block\\.vtu: [^\n]*(LZMA|lzma)"
    "vtu_lzma_truncated@opensn_gmsh_all_tets_lzma_appended.vtu@vtu_lzma_truncated\\.vtu: [^\n]*beyond the [0-9]+ appended bytes"
    "vtu_zlib_bad_base64@simfempy_mesh_tets_zlib_base64.vtu@vtu_zlib_bad_base64\\.vtu: [^\n]*base64"
    "gmsh22_no_tets@@gmsh22_no_tets\\.msh: [^\n]*tetrahedr")
  string(REPLACE "@" ";" _p "${_case}")
  list(GET _p 0 _name)
  list(GET _p 1 _needs)
  list(GET _p 2 _re)
  badinput_case(NAME mesh_${_name} ARGS simulate ${_in}/${_name}.toml --out ${_sim} REGEX "${_re}" KEEP ${_sim}
    NEEDS "${_needs}")
endforeach()

# ---- head scenes ---------------------------------------------------------------------------
set(_head ${_prev}/head)
foreach(_case
    "scene_unknown_shape@weights: [^\n]*mouthGrin"
    "scene_weight_range@weights: [^\n]*jawOpen[^\n]*(0\\.\\.1|0 <= )"
    "scene_level_range@head\\.level: [^\n]*expected"
    "scene_unknown_effect@effects: unknown effect 'gravitation' \\(known: "
    "scene_fat_poisson@materials\\.fat\\.poisson: [^\n]*expected -1 < poisson < 0\\.5"
    "scene_syntax@line [0-9]+, column [0-9]+: TOML syntax: "
    "scene_missing_model@head\\.model: [^\n]*model\\.h5"
    "scene_corrupt_model@model\\.h5: ")
  string(REPLACE "@" ";" _p "${_case}")
  list(GET _p 0 _name)
  list(GET _p 1 _re)
  badinput_case(NAME ${_name} ARGS simulate ${_in}/${_name}.toml --out ${_head} REGEX "${_name}\\.toml: ${_re}|${_re}"
    KEEP ${_head})
endforeach()

# ---- head scenes with a [sequence] ---------------------------------------------------------------
badinput_case(NAME scene_sequence_non_numeric ARGS simulate ${_in}/scene_sequence_non_numeric.toml --out ${_head}
  REGEX "take_non_numeric\\.csv: line 4, column [0-9]+ \\(JawOpen\\): not a number: '0\\.3x'" KEEP ${_head}
  NEEDS MySlate_3_Jason_Millers_iPhone.csv)
badinput_case(NAME scene_sequence_missing_column ARGS simulate ${_in}/scene_sequence_missing_column.toml --out ${_head}
  REGEX "take_missing_column\\.csv: header: no column for 2 of the 52 ARKit shapes: eyeBlinkLeft, jawOpen" KEEP ${_head}
  NEEDS MySlate_3_Jason_Millers_iPhone.csv)
badinput_case(NAME scene_sequence_missing_shapes_value ARGS simulate ${_in}/scene_sequence_missing_shapes_value.toml
  --out ${_head} REGEX "sequence\\.missing_shapes: got 'hold' \\(expected .error. or .zero.\\)" KEEP ${_head}
  NEEDS MySlate_3_Jason_Millers_iPhone.csv)
# The takes of study accuracy --sequence-take and bench solve --live-link: the same rule (exit 2
# naming the missing shapes; --missing-shapes zero holds them at 0), before any work.
badinput_case(NAME study_sequence_take_missing_column ARGS study accuracy --sequence-take ${_in}/take_missing_column.csv
  --out ${_b}/out_study_missing REGEX "take_missing_column\\.csv: header: no column for 2 of the 52 ARKit shapes: eyeBlinkLeft, jawOpen \\(expected all 52; --missing-shapes zero"
  NO_OUTPUT ${_b}/out_study_missing NEEDS MySlate_3_Jason_Millers_iPhone.csv)
badinput_case(NAME bench_live_link_missing_column ARGS bench solve --live-link ${_in}/take_missing_column.csv
  --out ${_b}/out_bench_missing REGEX "take_missing_column\\.csv: header: no column for 2 of the 52 ARKit shapes: eyeBlinkLeft, jawOpen \\(expected all 52; --missing-shapes zero"
  NO_OUTPUT ${_b}/out_bench_missing NEEDS MySlate_3_Jason_Millers_iPhone.csv)
badinput_case(NAME bench_missing_shapes_value ARGS bench solve --missing-shapes hold --out ${_b}/out_bench_missing_value
  REGEX "--missing-shapes: got 'hold' \\(expected error or zero\\)" NO_OUTPUT ${_b}/out_bench_missing_value)
badinput_case(NAME scene_sequence_keys_order ARGS simulate ${_in}/scene_sequence_keys_order.toml --out ${_head}
  REGEX "sequence\\.keys\\[1\\]\\.time: got 0\\.2 \\(expected times increasing" KEEP ${_head})
badinput_case(NAME scene_sequence_and_weights ARGS simulate ${_in}/scene_sequence_and_weights.toml --out ${_head}
  REGEX "frames: give one of weights, \\[\\[frames\\]\\] or \\[sequence\\]" KEEP ${_head})

# ---- sweep specs, Live Link Face takes, results files for restart ----------------------------
set(_res ${_prev}/results.h5)
foreach(_case
    "take_non_numeric@MySlate_3_Jason_Millers_iPhone.csv@take_non_numeric\\.csv: line 4, column [0-9]+ \\(JawOpen\\): not a number: '0\\.3x'"
    "take_unknown_column@MySlate_3_Jason_Millers_iPhone.csv@take_unknown_column\\.csv: [^\n]*JawOpening"
    "take_short_row@MySlate_3_Jason_Millers_iPhone.csv@take_short_row\\.csv: line 6[^\n]*20"
    "take_missing_column@MySlate_3_Jason_Millers_iPhone.csv@take_missing_column\\.csv: header: no column for 2 of the 52 ARKit shapes: eyeBlinkLeft, jawOpen"
    "missing_csv@@no_such_take\\.csv: [^\n]*(not exist|cannot open)"
    "syntax@@spec_syntax\\.toml: "
    "negative_stride@@stride[^\n]*expected")
  string(REPLACE "@" ";" _p "${_case}")
  list(GET _p 0 _name)
  list(GET _p 1 _needs)
  list(GET _p 2 _re)
  set(_spec spec_${_name})
  badinput_case(NAME ${_spec} ARGS sweep ${_in}/${_spec}.toml --out ${_res} REGEX "${_re}" KEEP ${_res}
    NEEDS "${_needs}")
endforeach()
# A valid spec aimed at a results file that is not HDF5: a restart must refuse it, not replace it.
badinput_case(NAME restart_not_hdf5 ARGS sweep ${_in}/spec_neutral.toml --out ${_in}/results_not_hdf5.h5 --restart
  REGEX "results_not_hdf5\\.h5: [^\n]*(HDF5|hdf5)" KEEP ${_in}/results_not_hdf5.h5)
badinput_case(NAME merge_not_hdf5 ARGS merge ${_in}/results_not_hdf5.h5 --out ${_b}/merged.h5
  REGEX "results_not_hdf5\\.h5: [^\n]*(HDF5|hdf5)" KEEP ${_in}/results_not_hdf5.h5 NO_OUTPUT ${_b}/merged.h5)

# ---- model folders and exported rigs -------------------------------------------------------
badinput_case(NAME export_rig_corrupt_model ARGS export-rig ${_in}/model_truncated --out ${_prev}/rig.sdrig
  REGEX "model\\.h5: " KEEP ${_prev}/rig.sdrig)

# ---- inference-library model files (the library's own error, through softdeca-animate) -------
set(_anim ${_prev}/animate)
set(_take ${PROJECT_SOURCE_DIR}/inputs/expressions/smile-blink.csv)
badinput_case(NAME sdm_wrong_magic EXE softdeca-animate ARGS ${_in}/model_wrong_magic.sdm ${_take} --out ${_anim}
  REGEX "model_wrong_magic\\.sdm: [^\n]*magic" KEEP ${_anim})
badinput_case(NAME sdm_empty EXE softdeca-animate ARGS ${_in}/model_empty.sdm ${_take} --out ${_anim}
  REGEX "model_empty\\.sdm: [^\n]*(truncated|empty)" KEEP ${_anim})
badinput_case(NAME eval_wrong_magic ARGS eval ${_in}/model_wrong_magic.sdm ${_res} --out ${_prev}/eval
  REGEX "model_wrong_magic\\.sdm: [^\n]*magic" KEEP ${_prev}/eval)

# ---- training configuration and results ---------------------------------------------------------
badinput_case(NAME train_config_syntax ARGS train ${_res} --out ${_prev}/train --config ${_in}/train_syntax.toml
  REGEX "train_syntax\\.toml: line 3, column [0-9]+: TOML syntax: " KEEP ${_prev}/train)
badinput_case(NAME train_results_not_hdf5 ARGS train ${_in}/results_not_hdf5.h5 --out ${_prev}/train
  REGEX "results_not_hdf5\\.h5: [^\n]*(HDF5|hdf5)" KEEP ${_prev}/train ${_in}/results_not_hdf5.h5)
