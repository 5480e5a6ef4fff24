# Label stability: the quick hard cases of fem/stability.hpp (docs/stability.md) on the template
# at level 3, one layer per tissue; the full set at production resolution is `softdeca study
# stability`.
softdeca_add_test(NAME fem_stability SOURCES test_stability.cpp LIBS softdeca_fem LABELS stability TIMEOUT 300)
# The Newton stop test with the inversion barrier: its reference is the start's residual without it.
softdeca_add_test(NAME fem_barrier_stop SOURCES test_barrier_stop.cpp LIBS softdeca_fem LABELS stability unit)
# The study command: bad options exit 2 and write nothing; the quick set through the CLI.
softdeca_add_cli_test(NAME cli_study_stability_bad_level
  ARGS study stability --out ${CMAKE_CURRENT_BINARY_DIR}/out_study_bad --level 9
  EXIT 2 REGEX "--level: got 9, expected level in 1\\.\\.6"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_study_bad)
softdeca_add_cli_test(NAME cli_study_stability_unknown_case
  ARGS study stability --out ${CMAKE_CURRENT_BINARY_DIR}/out_study_bad --quick --cases all_52,nope
  EXIT 2 REGEX "--cases: unknown case 'nope' in the quick set"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_study_bad)
# Level 3 with the example scenes' cache (below): at level 2 (162-vertex wraps) the physics-version-5
# volumetric muscle targets invert a tet in jaw_open_smile (min det F -0.0119; isochoric muscle
# targets 0.196); level 3 is valid (0.264) and, from the shared cache, 7 s against level 2's 12 s.
set(_l3_cache ${CMAKE_CURRENT_BINARY_DIR}/example_scenes/outputs/cache/template-L3-l1)
softdeca_add_cli_test(NAME cli_study_stability_quick
  ARGS study stability --out ${CMAKE_CURRENT_BINARY_DIR}/out_study_quick --level 3 --layers 1 --quick --cache ${_l3_cache}
  EXIT 0 REGEX "study stability: 9/9 ok" LABELS stability
  FRESH ${CMAKE_CURRENT_BINARY_DIR}/out_study_quick SUMMARY ${CMAKE_CURRENT_BINARY_DIR}/out_study_quick/summary.json
  SUMMARY_CHECKS "study=stability" "cases_total=9" "cases_ok=9" "cases.0.name=all_52" "cases.0.newton_iterations>0")
set_tests_properties(cli_study_stability_quick PROPERTIES FIXTURES_SETUP study_stability_quick
                     DEPENDS example_scene_contact)
# The full set's five lip-contact cases (--cases; cut template, effect contact) at level 3, one
# layer (issue 12's frames mouthClose, mouthRollUpper/Lower, mouthPressLeft/Right at 1): valid,
# and the output skin's lips free of intersections in each, where the linear rig's cross in
# mouthClose (404 face pairs; the rig's lips do not cross in the other four); mouthClose starts
# warm. Level 3 since template version 3: at level 2 (162-vertex wraps, 16-degree faces) the
# mouth cut found 3 cut faces (version 2: 6) and mouthClose took 1,292 Newton its from the
# fallback (457 s); at level 3 13 cut faces, 26 its warm, 8 s (2026-12-21).
# The level-3 template (model.h5 and its activations) comes from the example scenes' cache, which
# example_scene_contact fills (tests/fem/example_scenes.cmake; DEPENDS: after it when both run,
# else the study builds it there), instead of each level-3 study and bench building its own.
softdeca_add_cli_test(NAME cli_study_stability_contact
  ARGS study stability --out ${CMAKE_CURRENT_BINARY_DIR}/out_study_contact --level 3 --layers 1 --cache ${_l3_cache}
       --cases contact_mouth_close,contact_mouth_roll_upper,contact_mouth_roll_lower,contact_mouth_press_left,contact_mouth_press_right
  EXIT 0 REGEX "study stability: 5/5 ok, 5 valid" LABELS stability
  FRESH ${CMAKE_CURRENT_BINARY_DIR}/out_study_contact SUMMARY ${CMAKE_CURRENT_BINARY_DIR}/out_study_contact/summary.json
  SUMMARY_CHECKS "cases_total=5" "cases.0.name=contact_mouth_close" "cases.0.lip_self_intersections=0"
                 "cases.0.linear_lip_self_intersections>0" "cases.1.lip_self_intersections=0"
                 "cases.2.lip_self_intersections=0" "cases.3.lip_self_intersections=0"
                 "cases.4.lip_self_intersections=0" "cases.0.start=warm")
set_tests_properties(cli_study_stability_contact PROPERTIES FIXTURES_SETUP study_stability_contact
                     DEPENDS example_scene_contact)
# `softdeca study stability STUDY_ARGS` on 2 ranks (test NAME, output ONE_RANK_2ranks),
# then test CHECK: check_stability_ranks.py against the 1-rank run in ONE_RANK (fixture
# ONE_RANK_FIXTURE): equal within the solver tolerance.
function(stability_on_2_ranks)
  cmake_parse_arguments(S "" "NAME;CHECK;ONE_RANK;ONE_RANK_FIXTURE;REGEX" "STUDY_ARGS" ${ARGN})
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/${S_ONE_RANK}_2ranks)
  add_test(NAME ${S_NAME} COMMAND ${CMAKE_COMMAND} -DEXE=${MPIEXEC_EXECUTABLE}
    "-DARGS=${MPIEXEC_NUMPROC_FLAG};2;${MPIEXEC_PREFLAGS};$<TARGET_FILE:softdeca>;study;stability;--out;${_out};${S_STUDY_ARGS}"
    -DEXPECT_EXIT=0 "-DREGEX=${S_REGEX}" "-DFRESH=${_out}" -P ${PROJECT_SOURCE_DIR}/tests/run_cli.cmake)
  set_tests_properties(${S_NAME} PROPERTIES LABELS "cli;mpi;stability" PROCESSORS 2 TIMEOUT 300
    ENVIRONMENT "${SOFTDECA_MPI_ENV}" FIXTURES_SETUP ${S_NAME})
  add_test(NAME ${S_CHECK}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_stability_ranks.py ${CMAKE_CURRENT_BINARY_DIR}/${S_ONE_RANK} ${_out})
  set_tests_properties(${S_CHECK} PROPERTIES LABELS "stability;verification"
    FIXTURES_REQUIRED "${S_ONE_RANK_FIXTURE};${S_NAME}")
endfunction()

# Both on 2 ranks against that 1-rank run (check_stability_ranks.py): it ended
# DIVERGED_LINEAR_SOLVE after 51 Newton its where 1 rank converged in 21, until the smoothers
# estimated their eigenvalue bounds per matrix with contact (nonlinear_solver.cpp
# use_current_smoother_bounds, docs/stability.md). On 2 ranks only contact_mouth_close, the case
# that diverged there (mouthRollUpper, 6 Newton its, added 10 s on the loaded machine; the full
# set on 2 ranks: mpiexec -n 2 softdeca study stability).
stability_on_2_ranks(NAME cli_study_stability_contact_2ranks CHECK study_stability_contact_ranks_check
  ONE_RANK out_study_contact ONE_RANK_FIXTURE study_stability_contact REGEX "study stability: 1/1 ok, 1 valid"
  STUDY_ARGS --level 3 --layers 1 --cache ${_l3_cache} --cases contact_mouth_close)
set_tests_properties(cli_study_stability_contact_2ranks PROPERTIES DEPENDS example_scene_contact)
# The same quick set on 2 ranks (mpiexec), then the results against the 1-rank run: equal within
# the solver tolerance (check_stability_ranks.py).
stability_on_2_ranks(NAME cli_study_stability_quick_2ranks CHECK study_stability_ranks_check
  ONE_RANK out_study_quick ONE_RANK_FIXTURE study_stability_quick REGEX "study stability: 9/9 ok"
  STUDY_ARGS --level 3 --layers 1 --quick --cache ${_l3_cache})
set_tests_properties(cli_study_stability_quick_2ranks PROPERTIES DEPENDS example_scene_contact)
# The opt-in inversion barrier (-softdeca_inversion_barrier J0, materials/inversion_barrier.cpp) on
# the imported ICT-FaceKit rig at level 3, one layer: without it imported_ict_jaw_open and
# imported_ict_all_52 end with 1 inverted tet each (min det F -0.085 and -0.047, muscle layer),
# with J0 = 0.05 both valid (0.0147 and 0.066, 9 and 18 Newton its; 2026-12-21; with the activation
# edits of 18:35 in the tree 0.0158 and 0.042, 11 and 11). Registered only where the rig's file
# exists (../shared/data/external; the import cases are skipped without it).
set(_ict_rig ${PROJECT_SOURCE_DIR}/../shared/data/external/ict_facekit_arkit53.glb)
get_filename_component(_ict_rig ${_ict_rig} ABSOLUTE)
if(EXISTS ${_ict_rig})
  softdeca_add_cli_test(NAME cli_study_stability_inversion_barrier
    ARGS study stability --out ${CMAKE_CURRENT_BINARY_DIR}/out_study_barrier --level 3 --layers 1 --cache ${_l3_cache}
         --cases imported_ict_jaw_open,imported_ict_all_52 -softdeca_inversion_barrier 0.05
    EXIT 0 REGEX "study stability: 2/2 ok, 2 valid" LABELS stability
    FRESH ${CMAKE_CURRENT_BINARY_DIR}/out_study_barrier SUMMARY ${CMAKE_CURRENT_BINARY_DIR}/out_study_barrier/summary.json
    SUMMARY_CHECKS "inversion_barrier.threshold>0.0499" "inversion_barrier.threshold<0.0501" "inversion_barrier.stiffness>99.9" "inversion_barrier.stiffness<100.1" "cases.0.name=imported_ict_jaw_open"
                   "cases.0.inverted_tets=0" "cases.0.min_det_F>0" "cases.1.inverted_tets=0" "cases.1.min_det_F>0")
  set_tests_properties(cli_study_stability_inversion_barrier PROPERTIES DEPENDS example_scene_contact)
else()
  message(STATUS "cli_study_stability_inversion_barrier not registered: ${_ict_rig} absent")
endif()
