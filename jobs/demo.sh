#!/usr/bin/env bash
# The main job on the built-in default (outputs/demo/, or $1):
#   1. the template head (level 4, 2 layers per tissue) with its checks;
#   2. two identities from the procedural identity space, the LHM fitted to both;
#   3. the demo scene (template smiling, jaw half open) through the head FEM;
#   4. the demo sweep on 2 MPI ranks into one parallel HDF5 file;
#   5. a small hypernetwork trained on that sweep, and its errors against the FEM (softdeca eval);
#   6. a Live Link Face take animated through the inference library (softdeca-animate) on the
#      template's rig exported with softdeca export-rig.
# Optional: jobs/demo.sh OUT RIG.glb adds
#   7. the rig imported (softdeca import, docs/import.md) and smiling / half opening its jaw.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/jobs/setup.sh"
source "$root/jobs/env.sh"
exe="${SOFTDECA_BUILD_DIR:-$root/build}/src/cli/softdeca"
out="$(realpath -m "${1:-$root/outputs/demo}")"
mkdir -p "$out"
cd "$root"

figures() {  # print the key figures of a summary.json
  /usr/bin/python3 - "$@" <<'PY' || cat "$@"
import json, sys
for path in sys.argv[1:]:
    s = json.load(open(path))
    print(f"-- {path}")
    for k, v in s.items():
        text = json.dumps(v)
        print(f"   {k}: {text[:300]}{'...' if len(text) > 300 else ''}")
PY
}

echo "== 1. template head (level 4, 2 layers per tissue)"
"$exe" template --level 4 --layers 2 --out "$out/template"
figures "$out/template/summary.json"

echo "== 2. two identities, LHM fitted to both"
"$exe" identity --seed 7 --count 2 --model "$out/template" --out "$out/identities"
for i in 0 1; do
  "$exe" fit --skin "$out/identities/identity_00$i.obj" --template "$out/template" --out "$out/fit_$i"
  figures "$out/fit_$i/summary.json"
done

echo "== 3. demo scene: jawOpen=0.5, mouthSmileLeft=1, mouthSmileRight=1"
"$exe" simulate "$root/inputs/scenes/demo.toml" --out "$out/simulate" -snes_converged_reason
figures "$out/simulate/summary.json"

echo "== 4. demo sweep on 2 ranks"
mkdir -p "$out/sweep"
# A rerun continues the demo's results file; one that another physics or template computed (an
# earlier build's demo) cannot be continued, so it is kept aside under its version and the sweep
# starts anew.
if [ -f "$out/sweep/demo.h5" ]; then
  was=$("$exe" sweep-status "$out/sweep/demo.h5" | /usr/bin/python3 -c \
    'import json, sys; j = json.load(sys.stdin); print(j["physics_version"], j["template_version"], j["physics_options"] or "-")')
  now=$("$exe" info | /usr/bin/python3 -c \
    'import json, sys; j = json.load(sys.stdin); print(j["physics_version"], j["template_version"], "-")')
  if [ "$was" != "$now" ]; then
    kept="$out/sweep/demo-physics-${was%% *}-$(date +%Y%m%dT%H%M%S).h5"
    echo "   $out/sweep/demo.h5 was computed by physics/template/options $was, this build computes $now: kept as $kept"
    mv "$out/sweep/demo.h5" "$kept"
  fi
fi
"$root/jobs/sweep-local.sh" "$root/inputs/sweeps/demo.toml" "$out/sweep/demo.h5" 2

echo "== 5. hypernetwork trained on the demo sweep, evaluated against the FEM"
"$exe" train "$out/sweep/demo.h5" --out "$out/model"
"$exe" eval "$out/model" "$out/sweep/demo.h5" --out "$out/eval"
figures "$out/eval/summary.json"

echo "== 6. a Live Link Face take through the inference library"
take="$root/../shared/data/external/MySlate_3_Jason_Millers_iPhone.csv"
[ -f "$take" ] || take="$root/inputs/expressions/smile-blink.csv"
"$exe" export-rig "$out/template" --out "$out/rig/template.sdrig"
"${SOFTDECA_BUILD_DIR:-$root/build}/src/infer/softdeca-animate" "$out/model/model.sdm" "$take" \
  --rig "$out/rig/template.sdrig" --out "$out/animate" --stride 4 --frames 40
figures "$out/animate/summary.json"
if [ -n "${2:-}" ]; then
  echo "== 7. rig $2 imported, a smile and jawOpen=0.5 through the head FEM"
  "$exe" import "$2" --out "$out/import"
  figures "$out/import/summary.json"
  cat >"$out/import_scene.toml" <<TOML
kind = "head"
effects = ["elasticity", "muscles", "jaw"]
[[frames]]
name = "smile"
weights = "mouthSmileLeft=1, mouthSmileRight=1"
[[frames]]
name = "jaw_half_open"
weights = "jawOpen=0.5"
[head]
model = "$out/import"
[materials]
fat = { model = "stable-neo-hookean", youngs_kpa = 5.0, poisson = 0.45, density = 1000.0 }
muscle = { model = "stable-neo-hookean", youngs_kpa = 15.0, poisson = 0.45, density = 1060.0 }
TOML
  "$exe" simulate "$out/import_scene.toml" --out "$out/import_simulate" -snes_converged_reason
  figures "$out/import_simulate/summary.json"
fi
echo "outputs in $out"
