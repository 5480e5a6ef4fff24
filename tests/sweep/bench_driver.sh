#!/usr/bin/env bash
# Driver benchmark (not a ctest): the bench spec on 1 and 2 ranks with the analytic evaluator,
# printing samples/s, speed-up, HDF5 fraction and peak memory per rank from summary.json.
#   tests/sweep/bench_driver.sh [build dir] [analytic knobs...]   default knobs: --sleep-ms 50
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build=${1:-$root/build}
shift || true
knobs=("$@")
((${#knobs[@]})) || knobs=(--sleep-ms 50)
source "$root/jobs/env.sh"
work=$(mktemp -d)
for n in 1 2; do
  mpirun -n $n "$build/tests/sweep/softdeca_sweep_analytic" "$root/tests/sweep/specs/bench.toml" \
    --out "$work/r$n.h5" --progress-seconds 1000 "${knobs[@]}" 2>/dev/null
done
/usr/bin/python3 - "$work" <<'PY'
import json, sys
r = {n: json.load(open(f"{sys.argv[1]}/r{n}.summary.json")) for n in (1, 2)}
for n, j in r.items():
    ranks = j["per_rank"]
    print(f"{n} rank(s): {j['samples_per_second']:.2f} samples/s, HDF5 {100*j['hdf5_fraction']:.2f}% of wall "
          f"(row writes {sum(x['hdf5_row_write_seconds'] for x in ranks)/j['finished_this_run']*1e3:.2f} ms/sample, "
          f"open+close {max(x['hdf5_open_close_seconds'] for x in ranks):.2f} s), "
          f"peak RSS per rank {[round(x['peak_rss_mb'],1) for x in ranks]} MB")
print(f"speed-up 2 vs 1 rank: {r[2]['samples_per_second']/r[1]['samples_per_second']:.2f}x")
PY
rm -rf "$work"
