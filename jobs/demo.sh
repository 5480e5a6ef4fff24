#!/usr/bin/env bash
# The main job on the built-in default: build the template head, sample two identities, fit the
# layered head model to both and print their figures. Output: outputs/demo/ (or $1).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/jobs/setup.sh"
source "$root/jobs/env.sh"
exe="${SOFTDECA_BUILD_DIR:-$root/build}/src/cli/softdeca"
out="${1:-$root/outputs/demo}"
mkdir -p "$out"

echo "== template head (level 4, 2 layers per tissue)"
"$exe" template --level 4 --layers 2 --out "$out/template"
echo "== two identities from the procedural identity space"
"$exe" identity --seed 7 --count 2 --model "$out/template" --out "$out/identities"
for i in 0 1; do
  echo "== fit the layered head model to identity $i"
  "$exe" fit --skin "$out/identities/identity_00$i.obj" --template "$out/template" --out "$out/fit_$i"
done
echo "== figures"
/usr/bin/python3 - "$out" <<'PY' 2>/dev/null || for d in template fit_0 fit_1; do echo "-- $d"; cat "$out/$d/summary.json"; done
import json, sys, os
out = sys.argv[1]
for d in ("template", "fit_0", "fit_1"):
    s = json.load(open(os.path.join(out, d, "summary.json")))
    print(f"-- {d}: ok={s.get('ok')}")
    for key in ("counts", "tets", "wraps", "tissue_depth", "embedding", "timings"):
        if key in s:
            print(f"   {key}: {json.dumps(s[key])[:400]}")
PY
echo "outputs in $out"
