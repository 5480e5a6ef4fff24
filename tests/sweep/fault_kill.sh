#!/usr/bin/env bash
# Fault injection: kill -9 one rank mid-sweep. The file stays readable and every row marked done
# equals the uninterrupted run's; a restart completes it to the same file. A truncated or
# corrupted results file on restart gives exit 2 with a clear message and is left untouched.
set -euo pipefail
source "$(dirname "$0")/lib.sh" "$@"
reference

mkdir -p "$work/pids"
mpirun -n 2 "$analytic" "$spec" --out "$work/killed.h5" "${knobs[@]}" --pid-dir "$work/pids" &
mpirun_pid=$!
wait_rows "$work/killed.h5" 6
kill -9 "$(cat "$work/pids/rank1.pid")" || fail "rank 1 was not running any more"
set +e; wait "$mpirun_pid"; rc=$?; set -e
echo "mpirun after kill -9 of rank 1: exit $rc"
[ "$rc" -ne 0 ] || fail "mpirun exited 0 after a rank was killed"

"$softdeca" sweep-status "$work/killed.h5" --same-as "$work/ref.h5" --done-only \
  || fail "after kill -9 a done row differs from the uninterrupted run (or the file is unreadable)"
pending=$(status_field "$work/killed.h5" pending)
[ "$pending" -gt 0 ] || fail "the killed run had already finished; nothing tested"
echo "killed file readable, $pending rows pending, done rows complete"

cp "$work/killed.h5" "$work/truncated.h5"
truncate -s $(( $(stat -c %s "$work/truncated.h5") / 2 )) "$work/truncated.h5"
cp "$work/killed.h5" "$work/corrupted.h5"
printf 'garbage garbage garbage garbage' | dd of="$work/corrupted.h5" conv=notrunc status=none

mpirun -n 2 "$analytic" "$spec" --out "$work/killed.h5" "${knobs[@]}" --restart || fail "restart failed"
"$softdeca" sweep-status "$work/killed.h5" --same-as "$work/ref.h5" || fail "restarted file differs from the uninterrupted run"
[ "$(status_field "$work/killed.h5" pending)" = 0 ] || fail "rows left pending after restart"

for bad in truncated corrupted; do
  sum=$(md5sum < "$work/$bad.h5")
  set +e
  out=$(mpirun -n 2 "$analytic" "$spec" --out "$work/$bad.h5" --restart 2>&1); rc=$?
  set -e
  echo "$out" | grep -q "$bad.h5: .*left untouched" || fail "$bad: unclear message: $out"
  [ "$rc" = 2 ] || fail "$bad restart: exit $rc, expected 2"
  [ "$(md5sum < "$work/$bad.h5")" = "$sum" ] || fail "$bad file was modified"
done
echo "PASS"
