#!/usr/bin/python3
"""The same hard cases on 1 and 2 ranks agree within the solver tolerance (issue 13):
   check_stability_ranks.py ONE_RANK_DIR TWO_RANK_DIR
both `softdeca study stability` summaries (--quick, or --cases on 2 ranks a subset of the 1-rank
run's: the contact check): every 2-rank case run on 1 rank too, with the same status; at each
solution the energy (1e-6 relative to the larger of |E| and |E_rest|), min det F (relative 1e-4), the rig share (1e-4) and the fat
and skin volume changes (1e-4 %) agree: head frames stop at Newton rtol 1e-5 (fem::kHeadFrameRtol),
so two solutions of one case differ by up to about 2e-5 % in volume. Newton iterations may differ
(the parallel linear solves take other paths to the same minimum). Exits 1 with the failed checks listed."""
import json
import os
import sys

one = json.load(open(os.path.join(sys.argv[1], "summary.json")))
two = json.load(open(os.path.join(sys.argv[2], "summary.json")))
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


check(one["ranks"] == 1 and two["ranks"] == 2, "ranks 1 and 2 (%s, %s)" % (one["ranks"], two["ranks"]))
by_name = {c["name"]: c for c in one["cases"]}
names = [c["name"] for c in two["cases"]]
check(len(names) > 0 and all(n in by_name for n in names), "the 2-rank cases %s run on 1 rank too" % names)
for b in two["cases"]:
    n = b["name"]
    if n not in by_name:
        continue
    a = by_name[n]
    check(a["status"] == b["status"], "%s: status %s / %s (1 / 2 ranks)" % (n, a["status"], b["status"]))
    if a["status"] != "valid" or b["status"] != "valid":
        continue
    # Relative to the case's energy scale: the solution's energy can be near 0 (gravity's work
    # cancels the elastic energy) while the rest state's is not (all_effects_jump_50ms: -110
    # against 730), and a difference at the solver tolerance would look large against -110.
    scale = max(abs(a["energy_solution"]), abs(a["energy_rest"]), 1e-12)
    de = abs(a["energy_solution"] - b["energy_solution"]) / scale
    check(de <= 1e-6, "%s: energy %.10g vs %.10g (relative to %.4g: %.1e)" %
          (n, a["energy_solution"], b["energy_solution"], scale, de))
    dj = abs(a["min_det_F"] - b["min_det_F"]) / abs(a["min_det_F"])
    check(dj <= 1e-4, "%s: min det F %.6g vs %.6g" % (n, a["min_det_F"], b["min_det_F"]))
    check(abs(a["rig_share"] - b["rig_share"]) <= 1e-4, "%s: rig share %.6f vs %.6f" % (n, a["rig_share"], b["rig_share"]))
    check(a.get("lip_self_intersections") == b.get("lip_self_intersections"),
          "%s: lip self-intersections %s on both" % (n, a.get("lip_self_intersections")))
    for k in ("fat_volume_change_percent", "skin_volume_change_percent"):
        check(abs(a[k] - b[k]) <= 1e-4, "%s: %s %.6f vs %.6f" % (n, k, a[k], b[k]))
if failures:
    print("%d check(s) failed" % len(failures))
    sys.exit(1)
