#!/usr/bin/env bash
# Sequences with inertia in the production sweep (real head FEM, level 3, one layer): a
# sequence for one identity and material is one unit of work, one row per frame. The same rows
# bitwise on 2 ranks and on 1 rank, and after a run killed with SIGKILL (groups in the middle of
# a sequence) and restarted: an incomplete sequence is redone from its first frame. A frame that
# fails is recorded with its reason, the frames after it as not run, and the sweep goes on.
set -euo pipefail
source "$(dirname "$0")/lib.sh" "$@"
spec=$src/tests/sweep/specs/fem-sequence.toml
cache=$work/identity-cache
run() { "$@" --cache-dir "$cache" --progress-seconds 1000; }
# /samples/DATASET of FILE as one value per line (h5dump).
column() { h5dump -d "/samples/$2" -y -w 0 -o "$work/col.txt" "$1" >/dev/null && tr -d ' \n' < "$work/col.txt" | tr ',' '\n'; }

run mpirun -n 2 "$softdeca" sweep "$spec" --out "$work/ref.h5" || fail "2-rank reference run failed"
[ "$(status_field "$work/ref.h5" done)" = 16 ] || fail "expected 16 rows done ((1 expression + 2 sequences of 4 and 3 frames) x 2 materials)"
frames=$(column "$work/ref.h5" frame | paste -sd' ' -)
[ "$frames" = "0 0 0 1 2 3 0 1 2 3 0 1 2 0 1 2" ] || fail "frame column: $frames"
[ "$(column "$work/ref.h5" sequence | sort -n -u | paste -sd' ' -)" = "-1 0 1" ] || fail "sequence column"
grep -q '"units_total": 6' "$work/ref.summary.json" || fail "expected 6 units in summary.json"

# 1 rank in reverse order: every unit after another kind of unit than on 2 ranks.
run "$softdeca" sweep "$spec" --out "$work/one.h5" --reverse-order || fail "1-rank run failed"
"$softdeca" sweep-status "$work/one.h5" --same-as "$work/ref.h5" || fail "1 rank (reverse order) and 2 ranks differ"

# Kill both ranks once 4 rows are finished (one group is then inside a sequence); restart.
run mpirun -n 2 "$softdeca" sweep "$spec" --out "$work/killed.h5" &
mpirun_pid=$!
wait_rows "$work/killed.h5" 4
pkill -9 -f "sweep $spec --out $work/killed.h5" || fail "the sweep had already finished before 4 rows"
set +e; wait "$mpirun_pid"; rc=$?; set -e
[ "$rc" -ne 0 ] || fail "mpirun exited 0 after its ranks were killed"
"$softdeca" sweep-status "$work/killed.h5" --same-as "$work/ref.h5" --done-only || fail "a done row differs after the kill"
pending=$(status_field "$work/killed.h5" pending)
[ "$pending" -gt 0 ] || fail "nothing left pending after the kill; nothing tested"
echo "killed at >= 4 finished rows: $pending pending"
run mpirun -n 2 "$softdeca" sweep "$spec" --out "$work/killed.h5" --restart || fail "restart failed"
"$softdeca" sweep-status "$work/killed.h5" --same-as "$work/ref.h5" || fail "restarted file differs from the uninterrupted run"

# A frame that cannot converge (fem-sequence-fail.toml: one Newton iteration, load steps >= 1/2,
# one retry): recorded with its reason, the frames after it as not run, the sweep goes on (exit 3).
set +e; run "$softdeca" sweep "$src/tests/sweep/specs/fem-sequence-fail.toml" --out "$work/fail.h5"; rc=$?; set -e
[ "$rc" = 3 ] || fail "a sweep with a failed frame exited $rc (expected 3)"
[ "$(column "$work/fail.h5" status | paste -sd' ' -)" = "1 2 2" ] || fail "statuses: $(column "$work/fail.h5" status | paste -sd' ' -)"
h5dump -d /samples/reason "$work/fail.h5" > "$work/reasons.txt"
grep -q '"after 2 tries: frame 1: not converged (DIVERGED' "$work/reasons.txt" || { cat "$work/reasons.txt"; fail "frame 1 is not recorded as failed with its reason"; }
grep -q '"not run: frame 1 of the sequence failed"' "$work/reasons.txt" || fail "frame 2 is not recorded as not run"
echo "PASS"
