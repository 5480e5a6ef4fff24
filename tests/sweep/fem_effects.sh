#!/usr/bin/env bash
# Effect settings sampled per row like material parameters (issue 12; specs/fem-effects.toml:
# weight-change's fat volume factor and local-materials' Young's multiplier of the left cheek, 3
# Sobol rows, real head FEM at level 2). Checks: the columns are named in /meta/param_names; the
# rows differ (the 8 material parameters are the same in every row, so only the sampled effect
# settings can make them differ); 1 rank in reverse order gives the 2-rank rows bitwise (a row's
# result depends only on the row); and row 0 equals, bitwise, a sweep that fixes the same values
# in the effects' own tables ([weight_change], [local_materials.youngs]).
set -euo pipefail
source "$(dirname "$0")/lib.sh" "$@"
spec=$src/tests/sweep/specs/fem-effects.toml
cache=$work/identity-cache
run() { "$@" --cache-dir "$cache" --progress-seconds 1000; }
# Row ROW of /samples/DATASET of FILE, one value per line at full precision.
row() {
  local dims
  dims=$(h5dump -H -d "/samples/$2" "$1" | sed -n 's/.*DATASPACE  SIMPLE { ( \([0-9, ]*\) ).*/\1/p' | tr -d ' ')
  local rest=${dims#*,}
  local count="1,$rest" start="$3,$(echo "$rest" | sed 's/[0-9][0-9]*/0/g')"
  h5dump -d "/samples/$2" -s "$start" -c "$count" -m '%.17g' -y -w 0 -o "$work/row.txt" "$1" >/dev/null
  tr -d ' \n' < "$work/row.txt" | tr ',' '\n'
}

run mpirun -n 2 "$softdeca" sweep "$spec" --out "$work/ref.h5" || fail "2-rank run failed"
[ "$(status_field "$work/ref.h5" done)" = 3 ] || fail "expected 3 rows done"
h5dump -w 0 -d /meta/param_names "$work/ref.h5" > "$work/names.txt"
grep -q '"fat_targeting", "weight_change.fat_volume_factor", "local_materials.youngs.cheek_left"' "$work/names.txt" ||
  { cat "$work/names.txt"; fail "effect columns not named in /meta/param_names"; }
row "$work/ref.h5" positions 0 > "$work/p0.txt"
[ "$(wc -l < "$work/p0.txt")" -gt 1000 ] || fail "row 0 positions not read"
row "$work/ref.h5" positions 1 > "$work/p1.txt"
! cmp -s "$work/p0.txt" "$work/p1.txt" || fail "rows 0 and 1 have the same skin: the sampled effect settings are not applied"

run "$softdeca" sweep "$spec" --out "$work/one.h5" --reverse-order || fail "1-rank run failed"
"$softdeca" sweep-status "$work/one.h5" --same-as "$work/ref.h5" || fail "1 rank (reverse order) and 2 ranks differ"

# Row 0's sampled values, fixed in the effects' tables instead.
mapfile -t p < <(row "$work/ref.h5" params 0)
sed -e '/^\[materials.weight_change\]/,/^cheek_left/d' -e 's/^count = 3/count = 1/' "$spec" > "$work/fixed.toml"
printf '[weight_change]\nfat_volume_factor = %s\n[local_materials.youngs]\ncheek_left = %s\n' "${p[8]}" "${p[9]}" >> "$work/fixed.toml"
grep -q '^\[materials.weight_change\]' "$work/fixed.toml" && fail "fixed spec still samples"
run "$softdeca" sweep "$work/fixed.toml" --out "$work/fixed.h5" || { cat "$work/fixed.toml"; fail "fixed-settings run failed"; }
row "$work/fixed.h5" positions 0 > "$work/f0.txt"
cmp -s "$work/p0.txt" "$work/f0.txt" || fail "row 0 (factor ${p[8]}, cheek_left ${p[9]}) differs from the same values fixed in [weight_change]/[local_materials]"
echo "PASS (row 0: fat_volume_factor ${p[8]}, cheek_left youngs x ${p[9]})"
