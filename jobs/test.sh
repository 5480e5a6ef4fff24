#!/usr/bin/env bash
# The test command: set up (install + build), then run every test through ctest.
#   jobs/test.sh [ctest args...]      e.g. jobs/test.sh -L unit
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/jobs/setup.sh"
source "$root/jobs/env.sh"
build_dir="${SOFTDECA_BUILD_DIR:-$root/build}"
cd "$build_dir"
ctest --output-on-failure --timeout 900 -j "$(nproc)" "$@"
