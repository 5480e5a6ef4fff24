#!/usr/bin/env bash
# Results of different physics never mix: a file whose /meta/physics_version differs from what
# this build computes is not restarted (exit 2, file byte-identical), slices of two physics
# versions are not merged (exit 2, nothing written); the same version restarts and merges.
# The analytic stand-in plays the "newer build" with --physics-version.
set -euo pipefail
source "$(dirname "$0")/lib.sh" "$@"
sed -e "s|../expressions/|$src/inputs/expressions/|" "$spec" > "$work/tiny.toml"
run() { mpirun -n 2 "$analytic" "$work/tiny.toml" --sleep-ms 1 --cost-ms 1 "$@"; }

run --out "$work/v1.h5" --physics-version 1 || fail "run at physics version 1 failed"
restart_args=(--physics-version 2)
refused_restart "$work/tiny.toml" "$work/v1.h5" "/meta/physics_version: is 1, this run computes 2" \
  "refusing to restart \(file left untouched\)"
# Options that change the physics (fem::physics_options, e.g. -softdeca_target_inside_skin 1) are
# part of it: a restart with other ones is refused as well.
restart_args=(--physics-version 1 --physics-options "-softdeca_target_inside_skin 1")
refused_restart "$work/tiny.toml" "$work/v1.h5" \
  "/meta/physics_options: is none, this run computes '-softdeca_target_inside_skin 1'" \
  "refusing to restart \(file left untouched\)"
run --out "$work/v1.h5" --restart --physics-version 1 || fail "restart at the same physics version failed"
"$softdeca" sweep-status "$work/v1.h5" | grep -q '"physics_version":1,"physics_options":"","template_version":' ||
  fail "sweep-status does not report what computed the rows: $("$softdeca" sweep-status "$work/v1.h5")"

run --out "$work/slice0.h5" --slice 0/2 --physics-version 1 || fail "slice 0 failed"
run --out "$work/slice1.h5" --slice 1/2 --physics-version 2 || fail "slice 1 failed"
set +e
out=$("$softdeca" merge "$work/slice0.h5" "$work/slice1.h5" --out "$work/merged.h5" 2>&1); rc=$?
set -e
[ "$rc" = 2 ] || fail "merge of physics versions 1 and 2: exit $rc, expected 2 ($out)"
echo "$out" | grep -q "/meta/physics_version: is 2, .*slice0.h5 has 1" || fail "the refusal does not name the field: $out"
[ ! -e "$work/merged.h5" ] || fail "the refused merge wrote $work/merged.h5"
run --out "$work/slice1c.h5" --slice 1/2 --physics-version 1 --physics-options "-softdeca_target_blend sum" ||
  fail "slice 1 with -softdeca_target_blend sum failed"
set +e
out=$("$softdeca" merge "$work/slice0.h5" "$work/slice1c.h5" --out "$work/merged.h5" 2>&1); rc=$?
set -e
[ "$rc" = 2 ] || fail "merge of two physics options: exit $rc, expected 2 ($out)"
echo "$out" | grep -q "/meta/physics_options: is '-softdeca_target_blend sum', .*slice0.h5 has none" ||
  fail "the refusal does not name the options: $out"
[ ! -e "$work/merged.h5" ] || fail "the refused merge wrote $work/merged.h5"
run --out "$work/slice1b.h5" --slice 1/2 --physics-version 1 || fail "slice 1 at version 1 failed"
"$softdeca" merge "$work/slice0.h5" "$work/slice1b.h5" --out "$work/merged.h5" || fail "merge of one physics version failed"
"$softdeca" sweep-status "$work/merged.h5" --same-as "$work/v1.h5" || fail "merged slices differ from the direct run"
echo "PASS"
