# Expression sequences: Live Link Face takes, keyed sequences, XDMF and glb animation outputs.
softdeca_add_test(NAME fem_sequence SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_sequence.cpp
  LIBS softdeca_fem softdeca_lhm TinyGLTF::TinyGLTF LABELS unit)

# softdeca simulate with a [sequence]: every frame's skin, the XDMF series and the animated glb.
set(_seq_out ${PROJECT_BINARY_DIR}/tests/fem/cli_out/sequence)
softdeca_add_cli_test(NAME fem_cli_sequence_keys
  ARGS simulate ${CMAKE_CURRENT_LIST_DIR}/scenes/sequence_keys_small.toml --out ${_seq_out}/keys
  FRESH ${_seq_out}/keys SUMMARY ${_seq_out}/keys/summary.json
  SUMMARY_CHECKS "valid=true" "sequence.frames=4" "sequence.fps>19.99" "sequence.fps<20.01" "frames.3.name=frame_000003"
                 "frames.1.start=previous" "sequence.outputs.2=skin_animation.glb"
  REGEX "frame frame_000003 \\(4 of 4\\): solving; ETA"
  LABELS pipeline)
set(SOFTDECA_EXTERNAL_DATA ${PROJECT_SOURCE_DIR}/../shared/data/external)
if(EXISTS ${SOFTDECA_EXTERNAL_DATA}/MySlate_3_Jason_Millers_iPhone.csv)
  configure_file(${CMAKE_CURRENT_LIST_DIR}/scenes/sequence_take_small.toml.in
    ${CMAKE_CURRENT_BINARY_DIR}/sequence_take_small.toml @ONLY)
  softdeca_add_cli_test(NAME fem_cli_sequence_real_take
    ARGS simulate ${CMAKE_CURRENT_BINARY_DIR}/sequence_take_small.toml --out ${_seq_out}/take
    FRESH ${_seq_out}/take SUMMARY ${_seq_out}/take/summary.json
    SUMMARY_CHECKS "valid=true" "sequence.frames=4" "sequence.fps>59.99" "sequence.fps<60.01" "sequence.duration_s>0.999"
                   "sequence.duration_s<1.001"
    REGEX "9 head/eye rotation columns ignored"
    LABELS pipeline)
else()
  message(STATUS "fem_cli_sequence_real_take not registered: ${SOFTDECA_EXTERNAL_DATA}/MySlate_3_Jason_Millers_iPhone.csv is absent")
endif()
