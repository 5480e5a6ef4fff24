#!/usr/bin/env bash
# SIGUSR1 (Slurm's preemption warning) to mpirun: all ranks finish their sample, flush, exit 75;
# --restart completes the file bitwise equal to an uninterrupted run. A restart with another
# spec is refused (exit 2, file untouched).
set -euo pipefail
source "$(dirname "$0")/lib.sh" "$@"
reference

mpirun -n 2 "$analytic" "$spec" --out "$work/sig.h5" "${knobs[@]}" &
mpirun_pid=$!
wait_rows "$work/sig.h5" 6
kill -USR1 "$mpirun_pid" || fail "mpirun was not running any more"
set +e; wait "$mpirun_pid"; rc=$?; set -e
[ "$rc" = 75 ] || fail "interrupted run: exit $rc, expected 75"
pending=$(status_field "$work/sig.h5" pending)
[ "$pending" -gt 0 ] || fail "the run had already finished; nothing tested"
grep -q '"exit_code": 75' "$work/sig.summary.json" || fail "summary.json lacks exit_code 75"
echo "interrupted with $pending rows pending"

sed -e 's/seed = 11/seed = 12/' -e "s|../expressions/|$src/inputs/expressions/|" "$spec" > "$work/other.toml"
refused_restart "$work/other.toml" "$work/sig.h5" "another sweep spec"

mpirun -n 2 "$analytic" "$spec" --out "$work/sig.h5" "${knobs[@]}" --restart || fail "restart failed"
"$softdeca" sweep-status "$work/sig.h5" --same-as "$work/ref.h5" || fail "restarted file differs"
echo "PASS"
