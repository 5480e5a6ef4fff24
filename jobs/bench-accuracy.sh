#!/usr/bin/env bash
# What accuracy costs in time, for the head FEM: the template at several resolutions (wrap level
# L x tet layers per tissue K), each simulating the same frames:
#   smile      mouthSmileLeft = 1            (how much of the rig's motion the tets can carry)
#   demo       jawOpen 0.5 + smile L/R       (the demo scene's frame)
#   jaw_wide   jawOpen = 1                   (hard case: 20 degrees)
# Per resolution and frame: tets, Newton iterations, solve seconds, rig_share (share of the rig's
# motion reproduced, 1 = all of it), mean distance to the rig, min det F, valid. Writes
# OUT/summary.json and OUT/table.md (OUT defaults to outputs/bench/accuracy).
#   jobs/bench-accuracy.sh [OUT]      SOFTDECA_BENCH_RESOLUTIONS="4:1 4:2 5:1 5:2" (default)
#                                     SOFTDECA_BENCH_MATERIAL=stable-neo-hookean (default) | neo-hookean
# Needs a build (jobs/setup.sh). Timings are wall seconds on this machine, one frame at a time.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/jobs/env.sh"
exe="${SOFTDECA_BUILD_DIR:-$root/build}/src/cli/softdeca"
[ -x "$exe" ] || { echo "bench-accuracy: $exe not built (run jobs/setup.sh)" >&2; exit 2; }
out="$(realpath -m "${1:-$root/outputs/bench/accuracy}")"
resolutions=${SOFTDECA_BENCH_RESOLUTIONS:-"4:1 4:2 5:1 5:2"}
material=${SOFTDECA_BENCH_MATERIAL:-stable-neo-hookean}
mkdir -p "$out"
runs=()
for res in $resolutions; do
  level=${res%:*} layers=${res#*:}
  run="$out/L${level}-K${layers}"
  rm -rf "$run"
  echo "== level $level, $layers layer(s) per tissue"
  start=$(date +%s%N)
  "$exe" template --level "$level" --layers "$layers" --out "$run/template" > "$run.template.log" 2>&1 \
    || { cat "$run.template.log" >&2; exit 1; }
  template_ms=$(( ($(date +%s%N) - start) / 1000000 ))
  cat > "$run.scene.toml" <<SCENE
kind = "head"
effects = ["elasticity", "muscles", "jaw"]
[head]
model = "$run/template"
[materials]
fat = { model = "$material" }
muscle = { model = "$material" }
[[frames]]
name = "smile"
weights = "mouthSmileLeft=1"
[[frames]]
name = "demo"
weights = "jawOpen=0.5, mouthSmileLeft=1, mouthSmileRight=1"
[[frames]]
name = "jaw_wide"
weights = "jawOpen=1"
SCENE
  "$exe" simulate "$run.scene.toml" --out "$run/simulate" > "$run.simulate.log" 2>&1 || true  # invalid frames exit 1
  [ -f "$run/simulate/summary.json" ] || { cat "$run.simulate.log" >&2; exit 1; }
  echo "$template_ms" > "$run.template_ms"
  runs+=("$run")
done
/usr/bin/python3 - "$out" "$material" "${runs[@]}" <<'PY'
import json, os, sys
out, material, runs = sys.argv[1], sys.argv[2], sys.argv[3:]
rows = []
for run in runs:
    s = json.load(open(os.path.join(run, "simulate", "summary.json")))
    t = json.load(open(os.path.join(run, "template", "summary.json")))
    name = os.path.basename(run)
    for f in s["frames"]:
        rows.append({"resolution": name, "level": t["level"], "layers": t["counts"]["tets"]["layers_per_tissue"],
                     "tets": t["counts"]["tets"]["tets"], "frame": f["name"],
                     "newton_iterations": f["newton_iterations"], "solve_seconds": f["wall_seconds"],
                     "rig_share": f["rig_share"], "mean_distance_to_linear_mm": f["mean_distance_to_linear_mm"],
                     "mean_distance_rest_to_linear_mm": f["mean_distance_rest_to_linear_mm"],
                     "min_det_F": f["min_det_F"], "inverted_tets": f["inverted_tets"], "valid": f["valid"],
                     "template_seconds": int(open(run + ".template_ms").read()) / 1000.0,
                     "activation_seconds": s["effects"]["muscles"]["seconds"]})
json.dump({"command": "bench-accuracy", "material": material, "rows": rows}, open(os.path.join(out, "summary.json"), "w"), indent=2)
with open(os.path.join(out, "table.md"), "w") as md:
    md.write("| resolution | tets | frame | Newton its | solve s | rig share | mean dist to rig (mm) | rest to rig | min det F | valid |\n")
    md.write("|---|---|---|---|---|---|---|---|---|---|\n")
    for r in rows:
        md.write(f"| {r['resolution']} | {r['tets']:,} | {r['frame']} | {r['newton_iterations']} | {r['solve_seconds']:.1f} | "
                 f"{r['rig_share']:.3f} | {r['mean_distance_to_linear_mm']:.3f} | {r['mean_distance_rest_to_linear_mm']:.3f} | "
                 f"{r['min_det_F']:.3f} | {r['valid']} |\n")
print(open(os.path.join(out, "table.md")).read())
PY
