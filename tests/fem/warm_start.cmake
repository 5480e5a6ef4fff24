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
