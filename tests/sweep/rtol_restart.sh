#!/usr/bin/env bash
# Issue 9: head frames default to Newton rtol 1e-5 (was 1e-8). A results file written by a spec
# that relied on the old default carries the old hash; restarting it with the same spec (which now
# resolves to 1e-5) is refused (exit 2, file untouched) with a message naming the historical
# tolerance and the fix, and the spec with [solver] rtol = 1e-8 continues it.
set -euo pipefail
source "$(dirname "$0")/lib.sh" "$@"

# The tiny spec as an earlier spec would have resolved it: rtol = 1e-8 written out.
sed -e "s|../expressions/|$src/inputs/expressions/|" "$spec" > "$work/now.toml"
sed -e 's/^retries = 3$/retries = 3\nrtol = 1e-8/' "$work/now.toml" > "$work/old.toml"
grep -q '^rtol = 1e-8$' "$work/old.toml" || fail "could not write the old spec"

mpirun -n 2 "$analytic" "$work/old.toml" --out "$work/old.h5" --sleep-ms 1 --cost-ms 1 || fail "run with rtol 1e-8 failed"
refused_restart "$work/now.toml" "$work/old.h5" "defaulted to Newton rtol 1e-08" "add \[solver\] rtol = 1e-08"

mpirun -n 2 "$analytic" "$work/old.toml" --out "$work/old.h5" --restart --sleep-ms 1 --cost-ms 1 || fail "restart with rtol = 1e-8 failed"
echo "PASS"
