#!/usr/bin/env bash
# Sweep scaling: the same spec on 1 rank and on 2 ranks, each from a cold identity cache, in one
# run (compare the ratio, not the seconds: these machines are noisy). Writes DIR/summary.json
# (wall seconds, speed-up, the per-phase seconds of both runs) and DIR/table.md.
#   jobs/bench-sweep.sh [SPEC] [DIR]     defaults: inputs/sweeps/demo.toml outputs/bench/sweep
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/jobs/env.sh"
spec=$(realpath "${1:-$root/inputs/sweeps/demo.toml}")
dir=$(realpath -m "${2:-$root/outputs/bench/sweep}")
exe="${SOFTDECA_BUILD_DIR:-$root/build}/src/cli/softdeca"
rm -rf "$dir/r1" "$dir/r2"
mkdir -p "$dir"
for n in 1 2; do
  echo "[bench-sweep] $n rank(s): $spec"
  start=$EPOCHREALTIME
  mpirun -n "$n" "$exe" sweep "$spec" --out "$dir/r$n/results.h5" --cache-dir "$dir/r$n/identity-cache" \
    --progress-seconds 30
  echo "$start $EPOCHREALTIME" > "$dir/r$n/outer_seconds.txt"
done
"$exe" sweep-status "$dir/r2/results.h5" --same-as "$dir/r1/results.h5" > "$dir/same.json" || true
/usr/bin/python3 - "$dir" <<'PY'
import json, sys, os
d = sys.argv[1]
runs = {}
keys = ["wall_seconds", "evaluator_setup_seconds", "identity_build_seconds", "identity_load_seconds",
        "prepare_wait_seconds", "compute_seconds", "checkpoint_wait_seconds", "hdf5_seconds", "samples_per_second"]
for n in (1, 2):
    s = json.load(open(os.path.join(d, f"r{n}", "results.summary.json")))
    runs[n] = {k: s[k] for k in keys}
    t0, t1 = map(float, open(os.path.join(d, f"r{n}", "outer_seconds.txt")).read().split())
    runs[n]["process_seconds"] = t1 - t0
    runs[n]["status"] = s["status"]
same = json.load(open(os.path.join(d, "same.json")))
out = {"command": "bench-sweep", "spec": s["spec"], "samples": s["samples_total"],
       "one_rank": runs[1], "two_ranks": runs[2],
       "speedup_wall": runs[1]["wall_seconds"] / runs[2]["wall_seconds"],
       "speedup_process": runs[1]["process_seconds"] / runs[2]["process_seconds"],
       "rows_bitwise_equal": same.get("same", False)}
json.dump(out, open(os.path.join(d, "summary.json"), "w"), indent=2)
with open(os.path.join(d, "table.md"), "w") as t:
    t.write("| figure | 1 rank | 2 ranks |\n|---|---|---|\n")
    for k in ["process_seconds"] + keys:
        t.write(f"| {k} | {runs[1][k]:.3g} | {runs[2][k]:.3g} |\n")
    t.write(f"\nspeed-up (wall, inside the program): {out['speedup_wall']:.2f}x; "
            f"(whole process): {out['speedup_process']:.2f}x; rows bitwise equal: {out['rows_bitwise_equal']}\n")
print(open(os.path.join(d, "table.md")).read())
PY
