#!/usr/bin/env bash
# The test command: set up (install + build), then run every test through ctest.
#   jobs/test.sh [ctest args...]      e.g. jobs/test.sh -L unit
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/jobs/setup.sh"
# The core count before env.sh: GNU nproc reports OMP_NUM_THREADS (env.sh sets 1 for OpenBLAS), so
# a later `nproc` ran ctest on one core (-j 1) whatever the machine had.
cores="$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc)"
source "$root/jobs/env.sh"
build_dir="${SOFTDECA_BUILD_DIR:-$root/build}"
cd "$build_dir"
ctest --output-on-failure --timeout 900 -j "$cores" "$@"
