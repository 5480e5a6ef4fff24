#!/usr/bin/env bash
# Run a sweep on this machine with mpirun and print its summary.
#   jobs/sweep-local.sh [SPEC] [OUT.h5] [ranks] [sweep options...]
# Defaults: inputs/sweeps/demo.toml, outputs/sweep/demo.h5, 2 ranks. Reruns continue the file.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/jobs/env.sh"
spec=${1:-$root/inputs/sweeps/demo.toml}
out=${2:-$root/outputs/sweep/demo.h5}
ranks=${3:-2}
shift $(( $# < 3 ? $# : 3 ))
exe="${SOFTDECA_BUILD_DIR:-$root/build}/src/cli/softdeca"
extra=()
[ -e "$out" ] && extra+=(--restart)
set +e
mpirun -n "$ranks" "$exe" sweep "$spec" --out "$out" "${extra[@]}" "$@"
rc=$?
set -e
summary="${out%.*}.summary.json"
[ -f "$summary" ] && cat "$summary"
exit $rc
