# softdeca study accuracy (fem/accuracy_study.hpp, docs/accuracy-cost.md): bad options exit 2 and
# write nothing; the quick set (L2-K1, L3-K1 against L4-K1 at 1e-9, two frames) through the CLI,
# then check_accuracy_study.py asserts on what it wrote.
set(_acc ${CMAKE_CURRENT_BINARY_DIR}/out_study_accuracy)
softdeca_add_cli_test(NAME cli_study_accuracy_bad_tolerance
  ARGS study accuracy --out ${_acc}/bad --tolerances 1e-3,1e-20
  EXIT 2 REGEX "--tolerances: got '1e-20', expected a tolerance in \\[1e-12, 1e-1\\]")
softdeca_add_cli_test(NAME cli_study_accuracy_bad_level
  ARGS study accuracy --out ${_acc}/bad --reference 9:2
  EXIT 2 REGEX "--reference level: got 9, expected level in 1\\.\\.6")
softdeca_add_cli_test(NAME cli_study_accuracy_finer_than_reference
  ARGS study accuracy --out ${_acc}/bad --reference 4:1 --resolutions 3:1,5:1
  EXIT 2 REGEX "--resolutions: L5-K1 is finer than the reference 4:1")
softdeca_add_cli_test(NAME cli_study_accuracy_bad_solver
  ARGS study accuracy --out ${_acc}/bad --solvers mumps,lu
  EXIT 2 REGEX "--solvers")
softdeca_add_cli_test(NAME cli_study_accuracy_unknown_frame
  ARGS study accuracy --out ${_acc}/bad --frames smile_left,grin
  EXIT 2 REGEX "--frames: unknown frame 'grin' \\(expected all or some of: smile_left, jaw_half")
softdeca_add_cli_test(NAME cli_study_accuracy_bad_sequence_substeps
  ARGS study accuracy --out ${_acc}/bad --sequence-substeps 1,16 --sequence-reference bdf2:16
  EXIT 2 REGEX "--sequence-substeps: got 16, expected fewer than the reference's 16 substeps")
softdeca_add_cli_test(NAME cli_study_accuracy_bad_sequence_scheme
  ARGS study accuracy --out ${_acc}/bad --sequence-reference rk4:16
  EXIT 2 REGEX "--sequence-reference: unknown time scheme 'rk4' \\(expected one of: euler, bdf2, newmark\\)")
softdeca_add_cli_test(NAME cli_study_accuracy_bad_sequence_target
  ARGS study accuracy --out ${_acc}/bad --sequence-target mouthSmileLeft=2
  EXIT 2 REGEX "--sequence-target")
softdeca_add_cli_test(NAME cli_study_accuracy_bad_sequence_interval
  ARGS study accuracy --out ${_acc}/bad --sequence-interval 0
  EXIT 2 REGEX "--sequence-interval: got 0, expected \\(0, 1\\] s")
softdeca_add_cli_test(NAME cli_study_accuracy_missing_model
  ARGS study accuracy --out ${_acc}/bad --quick --model ${_acc}/no-such-model
  EXIT 2 REGEX "--model: no such file or folder")
# The tiny model of tests/train (48 vertices) is not of the template topology: exit 2 before any
# FEM solve, nothing written.
softdeca_add_cli_test(NAME cli_study_accuracy_model_topology
  ARGS study accuracy --out ${_acc}/bad --quick --model ${PROJECT_BINARY_DIR}/tests/train/cli_out/model
  EXIT 2 REGEX "num_vertices: 48 \\(expected the template skin's")
set_tests_properties(cli_study_accuracy_model_topology PROPERTIES FIXTURES_REQUIRED "train_tiny;train_tiny_model")
softdeca_add_cli_test(NAME cli_study_accuracy_quick
  ARGS study accuracy --out ${_acc}/quick --quick --cache ${_acc}/cache
  EXIT 0 REGEX "study accuracy: 8 points, 2/2 frames used" LABELS pipeline
  FRESH ${_acc}/quick SUMMARY ${_acc}/quick/summary.json
  SUMMARY_CHECKS "study=accuracy" "design=quick" "reference.label=L4-K1 tol 1e-09" "frames_used=2"
                 "points.0.label=L2-K1" "points.0.face.mean_mm>0")
set_tests_properties(cli_study_accuracy_quick PROPERTIES FIXTURES_SETUP study_accuracy_quick)
add_test(NAME study_accuracy_quick_check
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_accuracy_study.py ${_acc}/quick)
set_tests_properties(study_accuracy_quick_check PROPERTIES LABELS "cli;pipeline" FIXTURES_REQUIRED study_accuracy_quick)
softdeca_add_cli_test(NAME cli_study_accuracy_bad_sequence_take
  ARGS study accuracy --out ${_acc}/bad --sequence-take ${_acc}/no-such-take.csv
  EXIT 2 REGEX "no-such-take.csv")
softdeca_add_cli_test(NAME cli_study_accuracy_bad_sequence_stiffness_damping
  ARGS study accuracy --out ${_acc}/bad --sequence-stiffness-damping 20
  EXIT 2 REGEX "--sequence-stiffness-damping: got 20, expected \\[0, 10\\] s")
# --mouth-cut reaches the time-step part too: its template is cut like the frames' FEM settings
# (summary.json sequence.model_options says what was applied); one L2-K1 frame, one euler run.
softdeca_add_cli_test(NAME cli_study_accuracy_mouth_cut_sequence
  ARGS study accuracy --out ${_acc}/cut --cache ${_acc}/cache_cut --reference 2:1 --resolutions 2:1 --tolerances 1e-3
       --solvers cg-gamg --base 2:1 --frames smile_left --sequence 2:1 --sequence-frames 1 --sequence-substeps 1
       --sequence-reference euler:2 --sequence-schemes euler --mouth-cut
  EXIT 0 FRESH ${_acc}/cut SUMMARY ${_acc}/cut/summary.json LABELS pipeline
  SUMMARY_CHECKS "mouth_cut=true" "sequence.model_options.mouth_cut.applied=true"
                 "sequence.model_options.mouth_cut.duplicated_nodes>0")
