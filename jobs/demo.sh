#!/usr/bin/env bash
# The main job on the built-in default. For now: build the template head, sample two identities,
# fit the layered head model to both and print their figures. Output: outputs/demo/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/jobs/setup.sh"
source "$root/jobs/env.sh"
exe="${SOFTDECA_BUILD_DIR:-$root/build}/src/cli/softdeca"
out="${1:-$root/outputs/demo}"
"$exe" info --out "$out/info"
