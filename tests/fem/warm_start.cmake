# Issue 9: warm start, sequence start, skin detail layer, node extensions in the activation cache
# (sphere test head, level 2).
softdeca_add_test(NAME fem_warm_start SOURCES test_warm_start.cpp LIBS softdeca_fem LABELS unit verification)
softdeca_add_cli_test(NAME cli_simulate_head_bad_start
  ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/scenes/bad_start.toml --out ${CMAKE_CURRENT_BINARY_DIR}/out_bad_start
  EXIT 2 REGEX "bad_start\\.toml: head\\.start: got 'sideways', expected one of: shapes, previous, rest"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_bad_start)
softdeca_add_cli_test(NAME cli_bench_solve_bad_config
  ARGS bench solve --out ${CMAKE_CURRENT_BINARY_DIR}/out_bench_bad --configs shapes:superlu
  EXIT 2 REGEX "--configs: unknown linear solver 'superlu'"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_bench_bad)
# Two expressions of the fixed set on a level-2 template, both configurations: summary and table.
softdeca_add_cli_test(NAME cli_bench_solve_small
  ARGS bench solve --out ${CMAKE_CURRENT_BINARY_DIR}/out_bench_small --level 2 --layers 1 --expressions 2
  EXIT 0 REGEX "bench solve: template level 2" LABELS pipeline
  FRESH ${CMAKE_CURRENT_BINARY_DIR}/out_bench_small SUMMARY ${CMAKE_CURRENT_BINARY_DIR}/out_bench_small/summary.json
  SUMMARY_CHECKS "bench=solve" "configs.0.config=shapes:auto" "configs.1.config=rest:cg-gamg"
                 "expressions.0.name=smile_left" "configs.0.valid=2" "configs.1.valid=2" "configs.0.median_seconds>0")
# bench solve's selection and tolerance: --only names expressions of the set, START:PRESET:RTOL sets
# the Newton tolerance; the skin change against the first configuration is in the summary.
softdeca_add_cli_test(NAME cli_bench_solve_bad_rtol
  ARGS bench solve --out ${CMAKE_CURRENT_BINARY_DIR}/out_bench_bad_rtol --configs shapes:auto:2
  EXIT 2 REGEX "--configs: RTOL must be a number in \\(0, 1\\), got '2'"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_bench_bad_rtol)
softdeca_add_cli_test(NAME cli_bench_solve_bad_only
  ARGS bench solve --out ${CMAKE_CURRENT_BINARY_DIR}/out_bench_bad_only --only smile_left,grin
  EXIT 2 REGEX "--only: no expression 'grin' in the set"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_bench_bad_only)
softdeca_add_cli_test(NAME cli_bench_solve_only
  ARGS bench solve --out ${CMAKE_CURRENT_BINARY_DIR}/out_bench_only --level 2 --layers 1 --only brow_inner_up
       --configs shapes:cg-gamg-lag,shapes:auto:1e-5
  EXIT 0 REGEX "brow_inner_up" LABELS pipeline
  FRESH ${CMAKE_CURRENT_BINARY_DIR}/out_bench_only SUMMARY ${CMAKE_CURRENT_BINARY_DIR}/out_bench_only/summary.json
  SUMMARY_CHECKS "expressions.0.name=brow_inner_up" "configs.1.config=shapes:auto:1e-5" "configs.0.valid=1"
                 "configs.1.valid=1" "blas_threads=1")
# "One core" whatever the environment asks of OpenBLAS (bench sets one BLAS thread itself).
set_tests_properties(cli_bench_solve_only PROPERTIES ENVIRONMENT "${SOFTDECA_MPI_ENV};OPENBLAS_NUM_THREADS=2")
# The partial warm start on the template (level 3, one layer): a frame whose full warm start is not admissible.
softdeca_add_test(NAME fem_warm_start_partial SOURCES test_partial_warm_start.cpp LIBS softdeca_fem LABELS unit TIMEOUT 120)
# ":fresh" (a new SNES and preconditioner for every warm solve, the behaviour before they were
# kept) beside the default that keeps them: the same skins bitwise, and each configuration's
# median breakdown of a frame (phases, SNES, KSP, PC set-up) in the summary.
# Level 3 from the example scenes' cache: at level 2 jaw_wide inverts a tet with physics version
# 5's volumetric muscle targets (cli_study_stability_quick's note).
softdeca_add_cli_test(NAME cli_bench_solve_fresh_and_kept
  ARGS bench solve --out ${CMAKE_CURRENT_BINARY_DIR}/out_bench_fresh --level 3 --layers 1 --expressions 3
       --cache ${CMAKE_CURRENT_BINARY_DIR}/example_scenes/outputs/cache/template-L3-l1
       --configs shapes:auto:fresh,shapes:auto
  EXIT 0 REGEX "shapes:auto:fresh" LABELS pipeline
  FRESH ${CMAKE_CURRENT_BINARY_DIR}/out_bench_fresh SUMMARY ${CMAKE_CURRENT_BINARY_DIR}/out_bench_fresh/summary.json
  SUMMARY_CHECKS "configs.0.keep_warm_solver=false" "configs.1.keep_warm_solver=true" "configs.0.valid=3"
                 "configs.1.valid=3" "configs.1.median_breakdown_seconds.snes>0"
                 "configs.1.median_breakdown_seconds.ksp_solve>0" "configs.1.median_breakdown_seconds.pc_setup>0"
                 "expressions.1.configs.shapes:auto.max_skin_change_vs_first_config_mm<1e-12"
                 "expressions.2.configs.shapes:auto.max_skin_change_vs_first_config_mm<1e-12")
set_tests_properties(cli_bench_solve_fresh_and_kept PROPERTIES DEPENDS example_scene_contact)
# Per-configuration PETSc options ("+NAME=VALUE"): the warm preset's former default (no KSP floor,
# -softdeca_ksp_newton_floor 0) beside today's in one run, each with its own kept SNES
# (NonlinearSolver keys it by the options database); a bad "+" item is an input error.
softdeca_add_cli_test(NAME cli_bench_solve_config_options
  ARGS bench solve --out ${CMAKE_CURRENT_BINARY_DIR}/out_bench_options --level 2 --layers 1 --only brow_inner_up
       --configs shapes:auto,shapes:auto+softdeca_ksp_newton_floor=0
  EXIT 0 REGEX "softdeca_ksp_newton_floor=0" LABELS pipeline
  FRESH ${CMAKE_CURRENT_BINARY_DIR}/out_bench_options SUMMARY ${CMAKE_CURRENT_BINARY_DIR}/out_bench_options/summary.json
  SUMMARY_CHECKS "configs.1.petsc_options.-softdeca_ksp_newton_floor=0" "configs.0.valid=1" "configs.1.valid=1"
                 "configs.0.warm_starts=1" "configs.1.warm_starts=1")
softdeca_add_cli_test(NAME cli_bench_solve_bad_config_option
  ARGS bench solve --out ${CMAKE_CURRENT_BINARY_DIR}/out_bench_bad_option --configs shapes:auto+-ksp_rtol=1e-3
  EXIT 2 REGEX "--configs: expected \\+NAME=VALUE \\(NAME without its '-'\\)"
  NO_OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/out_bench_bad_option)
