#!/usr/bin/env bash
# The block problem of issue 9 (the plain-mesh peer comparison): a 100 mm cube of classic
# Neo-Hookean (E 10 kPa, nu 0.45), face x = 0 clamped, face x = 100 moved 50 mm along +x (ux only,
# free laterally: stretched to 1.5), Newton rtol 1e-9, on the box mesher's 16^3 and 24^3 cells x 6 tets
# (24,576 and 82,944 tets), 1 and 2 ranks, one linear solver preset after another (PETSc options,
# the same presets as fem/nonlinear_solver.hpp). Per run: wall and process CPU seconds of the
# solve, Newton iterations, load steps, the reaction force on x = 100 (N; it must not depend on the
# solver: 38.662376 and 38.487822 N before issue 9), and per rank the partition's owned and ghost
# nodes, tets assembled and counted and assembly seconds (summary.json's per_rank). Writes
# OUT/summary.json and OUT/table.md.
#   jobs/bench-block.sh [OUT]        (default outputs/bench/block)
#   SOFTDECA_BENCH_CELLS="16 24"  SOFTDECA_BENCH_RANKS="1 2"  SOFTDECA_BENCH_PRESETS="default before"
#   (more presets: plain-lag exact-first cg-gamg noreuse ew lag cholmod mumps)
#   SOFTDECA_BENCH_PEER=dolfinx|none (default: dolfinx where python3-dolfinx imports): the same
#   problem solved by DOLFINx (jobs/peer-dolfinx-block.py) on each mesh and rank count, in the same
#   run, so that the ratio compares like with like on a shared machine.
# DOLFINx 0.5.2 on the same problem (issue 9): 3.7 s (24,576 tets) and 17 s (82,944), 1 rank.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/jobs/env.sh"
exe="${SOFTDECA_BUILD_DIR:-$root/build}/src/cli/softdeca"
[ -x "$exe" ] || { echo "bench-block: $exe not built (run jobs/setup.sh)" >&2; exit 2; }
out="$(realpath -m "${1:-$root/outputs/bench/block}")"
cells_list=${SOFTDECA_BENCH_CELLS:-"16 24"}
ranks_list=${SOFTDECA_BENCH_RANKS:-"1 2"}
presets=${SOFTDECA_BENCH_PRESETS:-"default before"}
mkdir -p "$out"
peer=${SOFTDECA_BENCH_PEER:-}
if [ -z "$peer" ]; then
  /usr/bin/python3 -c "import dolfinx" 2>/dev/null && peer=dolfinx || peer=none
fi
case "$peer" in dolfinx|none) ;; *) echo "bench-block: SOFTDECA_BENCH_PEER=$peer, expected dolfinx or none" >&2; exit 2 ;; esac
# Preset -> PETSc options. "default": the mesh scenes' defaults (fem/scene.hpp
# mesh_scene_controls(): the whole load as the first continuation step, CG + GAMG with plain
# aggregation and KSP rtol 1e-4); "before": the defaults before (3 load steps from initial_step
# 0.25, CG + GAMG with smoothed aggregation and KSP rtol 1e-6: the scene sets initial_step, the
# options the rest); "cg-gamg": the former linear solver with the new load step; "plain-lag": the
# default with the preconditioner rebuilt every 2nd Newton step, also across load steps;
# "exact-first": the default, but the phased Newton begins with exact steps (before 2026-12-21); "noreuse":
# CG + GAMG rebuilding its interpolation at every Newton step. The others (ew, lag, cholmod, mumps)
# with the default load steps.
options_for() {
  case "$1" in
    default) echo "" ;;
    before|cg-gamg) echo "-pc_gamg_agg_nsmooths 1 -ksp_rtol 1e-6" ;;
    plain-lag) echo "-snes_lag_preconditioner 2 -snes_lag_preconditioner_persists" ;;
    exact-first) echo "-softdeca_psd_first 0" ;;
    noreuse) echo "-ksp_type cg -pc_type gamg -pc_gamg_reuse_interpolation false -snes_ksp_ew false" ;;
    ew) echo "-ksp_type cg -pc_type gamg -pc_gamg_reuse_interpolation true -snes_ksp_ew" ;;
    lag) echo "-ksp_type cg -pc_type gamg -pc_gamg_reuse_interpolation true -snes_ksp_ew -snes_lag_preconditioner 2" ;;
    cholmod) echo "-ksp_type preonly -pc_type cholesky -pc_factor_mat_solver_type cholmod -snes_ksp_ew false" ;;
    mumps) echo "-ksp_type preonly -pc_type cholesky -pc_factor_mat_solver_type mumps -snes_ksp_ew false" ;;
    *) echo "bench-block: unknown preset $1" >&2; exit 2 ;;
  esac
}
runs=()
for cells in $cells_list; do
  for step in default 0.25; do
  scene="$out/block$cells.toml"
  [ "$step" = default ] || scene="$out/block$cells-step$step.toml"
  {
  cat <<SCENE
kind = "mesh"
[mesh.box]
size = [100.0, 100.0, 100.0]
cells = [$cells, $cells, $cells]
[material]
model = "neo-hookean"
youngs_kpa = 10.0
poisson = 0.45
[[dirichlet]]
set = "xmin"
displacement = [0.0, 0.0, 0.0]
[[dirichlet]]
set = "xmax"
ux = 50.0
[solver]
rtol = 1e-9
SCENE
  [ "$step" = default ] || echo "initial_step = $step"
  } > "$scene"
  done
  for ranks in $ranks_list; do
    for preset in $presets; do
      [ "$ranks" -gt 1 ] && [ "$preset" = cholmod ] && continue  # CHOLMOD is sequential
      run="$out/c$cells-r$ranks-$preset"
      rm -rf "$run"
      echo "== $cells^3 cells, $ranks rank(s), $preset"
      scene="$out/block$cells.toml"
      [ "$preset" = before ] && scene="$out/block$cells-step0.25.toml"
      # shellcheck disable=SC2046
      mpirun --allow-run-as-root --oversubscribe -np "$ranks" "$exe" simulate "$scene" --out "$run" $(options_for "$preset") \
        > "$run.log" 2>&1 || true
      [ -f "$run/summary.json" ] || { tail -5 "$run.log" >&2; }
      runs+=("$cells:$ranks:$preset:$run")
    done
    if [ "$peer" = dolfinx ]; then
      echo "== $cells^3 cells, $ranks rank(s), DOLFINx"
      OMP_NUM_THREADS=1 mpirun --allow-run-as-root --oversubscribe -np "$ranks" /usr/bin/python3 \
        "$root/jobs/peer-dolfinx-block.py" --cells "$cells" --out "$out/c$cells-r$ranks-dolfinx.json" \
        > "$out/c$cells-r$ranks-dolfinx.log" 2>&1 || tail -5 "$out/c$cells-r$ranks-dolfinx.log" >&2
      runs+=("$cells:$ranks:dolfinx:$out/c$cells-r$ranks-dolfinx.json")
    fi
  done
done
/usr/bin/python3 - "$out" "${runs[@]}" <<'PY'
import json, os, sys
out, runs = sys.argv[1], sys.argv[2:]
rows = []
for r in runs:
    cells, ranks, preset, path = r.split(":", 3)
    if preset == "dolfinx":
        if os.path.exists(path):
            d = json.load(open(path))
            rows.append({"cells": int(cells), "tets": d["tets"], "ranks": int(ranks), "preset": "dolfinx " + d["version"],
                         "linear_solver": "cg + gamg (peer)", "ksp_pc": "cg/gamg", "converged": d["converged"],
                         "newton_iterations": d["newton_iterations"], "load_steps": d["load_steps"],
                         "solve_seconds": d["solve_seconds"], "solve_cpu_seconds": d["solve_cpu_seconds"],
                         "linear_solve_seconds": float("nan"), "reaction_x_N": d["reaction_x_N"], "peer": True})
        else:
            rows.append({"cells": int(cells), "ranks": int(ranks), "preset": "dolfinx", "failed": True})
        continue
    f = os.path.join(path, "summary.json")
    if not os.path.exists(f):
        rows.append({"cells": int(cells), "ranks": int(ranks), "preset": preset, "failed": True}); continue
    s = json.load(open(f))
    react = s.get("reaction_force_N", {}).get("xmax", [float("nan")] * 3)
    rows.append({"cells": int(cells), "tets": 6 * int(cells) ** 3, "ranks": int(ranks), "preset": preset,
                 "linear_solver": s.get("linear_solver", ""), "ksp_pc": s.get("ksp_pc", ""), "converged": s["converged"],
                 "newton_iterations": s["newton_iterations"], "load_steps": s["load_steps"],
                 "solve_seconds": s["wall_seconds"], "solve_cpu_seconds": s.get("cpu_seconds", float("nan")),
                 "linear_solve_seconds": s["wall_seconds_split"]["linear_solve"],
                 "reaction_x_N": react[0], "per_rank": s.get("per_rank")})
peer = {16: 3.7, 24: 17.0}  # the issue's DOLFINx figures, 1 rank
measured = {(w["cells"], w["ranks"]): w["solve_seconds"] for w in rows if w.get("peer") and w.get("converged")}
lines = ["# Block problem (100 mm cube, classic NH 10 kPa, nu 0.45, stretched to 1.5, rtol 1e-9)", "",
         "| tets | ranks | preset | Newton its | load steps | solve s | solve CPU s (all ranks) | linear solve s | DOLFINx 1-rank s (issue) / ours | DOLFINx s (this run) / ours | reaction x (N) |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]
for w in rows:
    if w.get("failed"):
        lines.append(f"| {6 * w['cells'] ** 3} | {w['ranks']} | {w['preset']} | failed | | | | | | | |"); continue
    ratio = peer.get(w["cells"], float("nan")) / w["solve_seconds"]
    here = measured.get((w["cells"], w["ranks"]), float("nan")) / w["solve_seconds"]
    lines.append(f"| {w['tets']} | {w['ranks']} | {w['preset']} | {w['newton_iterations']} | {w['load_steps']} | "
                 f"{w['solve_seconds']:.2f} | {w['solve_cpu_seconds']:.2f} | {w['linear_solve_seconds']:.2f} | {ratio:.2f} | {here:.2f} | {w['reaction_x_N']:.6f} |")
json.dump({"bench": "block", "dolfinx_1_rank_seconds": {"24576": 3.7, "82944": 17.0},
           "peer_seconds_this_run": {f"{6 * c ** 3}:{r}": t for (c, r), t in measured.items()}, "runs": rows},
          open(os.path.join(out, "summary.json"), "w"), indent=2)
open(os.path.join(out, "table.md"), "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
