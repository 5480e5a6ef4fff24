#!/usr/bin/env bash
# The production sweep (real head FEM, small resolution) on 2 ranks: a row's result depends only
# on the row. The same rows bitwise equal on 2 ranks, on 1 rank handed out in reverse order, and
# after a run killed with SIGKILL at two points (a fresh run and a restarted one) and restarted
# each time; the identity cache is built once and reused by the restarts.
set -euo pipefail
source "$(dirname "$0")/lib.sh" "$@"
spec=$src/tests/sweep/specs/fem-small.toml
cache=$work/identity-cache
run() { "$@" --cache-dir "$cache" --progress-seconds 1000; }

run mpirun -n 2 "$softdeca" sweep "$spec" --out "$work/ref.h5" || fail "2-rank reference run failed"
[ -d "$cache" ] || fail "no identity cache was written"
grep -Eq '"identities_prepared": 2(\.0)?,' "$work/ref.summary.json" || fail "expected 2 identities prepared once each"

run "$softdeca" sweep "$spec" --out "$work/one.h5" --reverse-order || fail "1-rank run failed"
"$softdeca" sweep-status "$work/one.h5" --same-as "$work/ref.h5" || fail "1 rank (reverse order) and 2 ranks differ"

# Kill both ranks with SIGKILL once 3 and 7 rows are finished; restart after each kill.
started=0
for at in 3 7; do
  flags=()
  [ "$started" = 1 ] && flags=(--restart)
  run mpirun -n 2 "$softdeca" sweep "$spec" --out "$work/killed.h5" "${flags[@]}" &
  mpirun_pid=$!
  started=1
  wait_rows "$work/killed.h5" "$at"
  pkill -9 -f "sweep $spec --out $work/killed.h5" || fail "the sweep had already finished before $at rows"
  set +e; wait "$mpirun_pid"; rc=$?; set -e
  [ "$rc" -ne 0 ] || fail "mpirun exited 0 after its ranks were killed"
  "$softdeca" sweep-status "$work/killed.h5" --same-as "$work/ref.h5" --done-only \
    || fail "after the kill at $at rows a done row differs from the uninterrupted run"
  pending=$(status_field "$work/killed.h5" pending)
  echo "killed at >= $at finished rows: $pending pending"
  [ "$pending" -gt 0 ] || fail "nothing left pending after the kill at $at rows; nothing tested"
done
run mpirun -n 2 "$softdeca" sweep "$spec" --out "$work/killed.h5" --restart > "$work/final.log" 2>&1 \
  || { cat "$work/final.log"; fail "final restart failed"; }
"$softdeca" sweep-status "$work/killed.h5" --same-as "$work/ref.h5" || fail "restarted file differs from the uninterrupted run"
# The restart loads the fitted identity from the cache instead of fitting it again.
! grep -q "fit proc-" "$work/final.log" || fail "the restart fitted an identity again instead of loading it from the cache"
echo "PASS"
