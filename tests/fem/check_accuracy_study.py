#!/usr/bin/python3
"""Checks what `softdeca study accuracy --quick` wrote (tests/fem/accuracy.cmake):
   check_accuracy_study.py OUT
the files exist; the reference against itself is exactly 0 and every other point is finite and
positive; the FEM skin (no detail layer) of the coarser level is further from the reference than
the finer one's (L2 > L3 > L4); the L vs L+1 steps are finite and positive (with the detail layer
they need not fall at these levels since physics version 5: L2->L3 0.031 mm, L3->L4 0.051 mm, the
lips; docs/accuracy-cost.md); the face mean equals the vertex-weighted mean of the face regions'
means; the Pareto flags agree with a recomputation; the CSV carries the same numbers as the JSON. The time
steps for sequences: every scheme and step ran valid, the reference against itself is 0, each
scheme's error falls when its step halves, inertia changes the skin (the quasi-static equilibrium
is not the dynamic reference), time_steps.csv matches the JSON.
Exits 1 with the failed checks listed."""
import csv
import importlib.util
import json
import math
import os
import sys

out = sys.argv[1]
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


for name in ("summary.json", "accuracy.csv", "accuracy.md"):
    check(os.path.getsize(os.path.join(out, name)) > 0, name + " written")
s = json.load(open(os.path.join(out, "summary.json")))
if importlib.util.find_spec("matplotlib"):
    check(s.get("png") == "accuracy.png" and os.path.getsize(os.path.join(out, "accuracy.png")) > 1000, "accuracy.png drawn")
else:
    check(s.get("png") is None and "png_skipped" in s, "no matplotlib: png skipped and said so")
points = {p["label"]: p for p in s["points"]}
ref = [p for p in s["points"] if p["kind"] == "reference"]
check(len(ref) == 1, "one reference point")
ref = ref[0]
check(all(ref["face"][k] == 0.0 for k in ("mean_mm", "p95_mm", "max_mm")), "reference against itself: 0 mm")
for p in s["points"]:
    f = p["face"]
    finite = all(math.isfinite(f[k]) for k in ("mean_mm", "p95_mm", "max_mm")) and math.isfinite(p["ms_per_frame"])
    check(finite and p["ms_per_frame"] > 0, p["label"] + ": finite, ms > 0")
    if p["kind"] != "reference":
        # mean <= max and p95 <= max always; mean <= p95 need not hold: a heavy tail (the detail
        # layer's difference sits on a few mouth vertices) puts the mean above the 95th percentile.
        check(0 < f["mean_mm"] <= f["max_mm"] and 0 <= f["p95_mm"] <= f["max_mm"],
              p["label"] + ": 0 < mean <= max, p95 <= max")
    # The face statistic pools the face regions' vertices: its mean is their count-weighted mean.
    regions = {k: v for k, v in p["regions"].items() if k not in ("neck", "scalp")}
    n = sum(r["count"] for r in regions.values())
    pooled = sum(r["mean_mm"] * r["count"] for r in regions.values()) / n
    check(n == f["count"] and abs(pooled - f["mean_mm"]) <= 1e-9 + 1e-9 * f["mean_mm"],
          p["label"] + ": face mean = pooled region means (%.6g vs %.6g)" % (pooled, f["mean_mm"]))
fem_only = [points[k]["face"]["mean_mm"] for k in ("L2-K1 no detail", "L3-K1 no detail", ref["label"] + " no detail")]
check(fem_only[0] > fem_only[1] > fem_only[2] > 0,
      "FEM skin (no detail): L2-K1 further from the reference than L3-K1 than L4-K1 (%.4f > %.4f > %.4f mm)" % tuple(fem_only))
check(points["L2-K1"]["ms_per_frame"] < ref["ms_per_frame"], "L2-K1 cheaper than the reference")
conv = s["convergence"]
check([(c["coarse"], c["fine"]) for c in conv] == [("L2-K1", "L3-K1"), ("L3-K1", "L4-K1 tol 1e-09")],
      "convergence steps L2->L3, L3->L4")
check(len(conv) == 2 and all(math.isfinite(c["face"]["mean_mm"]) and c["face"]["mean_mm"] > 0 for c in conv),
      "L vs L+1 steps finite and positive")
check(points["L3-K1 no detail"]["face"]["mean_mm"] != points["L3-K1"]["face"]["mean_mm"],
      "the detail layer changes the skin")
check(points["linear rig"]["ms_per_frame"] < points["L2-K1"]["ms_per_frame"], "the linear rig is cheaper than any FEM")
# Pareto, recomputed: not dominated by any other non-reference point.
cands = [p for p in s["points"] if p["pareto_candidate"]]
check(sorted(p["label"] for p in s["points"] if not p["pareto_candidate"]) == sorted([ref["label"], ref["label"] + " no detail"]),
      "only the reference's own solve (with and without the detail layer) is no Pareto candidate")
for p in cands:
    dominated = any(q is not p and q["ms_per_frame"] <= p["ms_per_frame"] and q["face"]["mean_mm"] <= p["face"]["mean_mm"]
                    and (q["ms_per_frame"] < p["ms_per_frame"] or q["face"]["mean_mm"] < p["face"]["mean_mm"]) for q in cands)
    check(p["pareto"] == (not dominated), p["label"] + ": Pareto flag " + str(p["pareto"]))
check(not ref["pareto"] and not points[ref["label"] + " no detail"]["pareto"], "the reference's solve is not on the front")
check([p["label"] for p in s["pareto_front"]] == [p["label"] for p in s["points"] if p["pareto"]], "pareto_front lists the flagged points")
rows = list(csv.DictReader(open(os.path.join(out, "accuracy.csv"))))
check([r["label"] for r in rows] == [p["label"] for p in s["points"]], "accuracy.csv: one row per point, same order")
for r in rows:
    p = points[r["label"]]
    check(abs(float(r["face_mean_mm"]) - p["face"]["mean_mm"]) <= 1e-5 * max(p["face"]["mean_mm"], 1e-12) and
          (r["pareto"] == "1") == p["pareto"], "accuracy.csv row " + r["label"] + " matches summary.json")
md = open(os.path.join(out, "accuracy.md")).read()
check("## Pareto front" in md and "## Convergence" in md and "| L3-K1 |" in md, "accuracy.md has the tables")
seq = s["sequence"]
check(isinstance(seq, dict) and seq["design"]["level"] == 2 and seq["design"]["frames"] == 4, "sequence: quick design L2, 4 frames")
trows = {r["label"]: r for r in seq["rows"]}
tref = [r for r in seq["rows"] if r["reference"]]
check(len(tref) == 1 and seq["rows"][-1]["reference"] and tref[0]["face"]["max_mm"] == 0.0, "time steps: one reference, last, 0 mm")
for r in seq["rows"]:
    check(r["valid_frames"] == r["frames"] == 4 and r["invalid_steps"] == 0 and math.isfinite(r["face"]["mean_mm"])
          and r["ms_per_frame"] > 0, r["label"] + ": 4/4 valid frames, finite")
for scheme in seq["design"]["schemes"]:
    coarse, fine = trows[scheme + " h 10 ms"], trows[scheme + " h 5 ms"]
    check(0 < fine["face"]["mean_mm"] < coarse["face"]["mean_mm"],
          "%s: error falls as h halves (%.4g -> %.4g mm)" % (scheme, coarse["face"]["mean_mm"], fine["face"]["mean_mm"]))
    check(fine["observed_order"] is not None and coarse["observed_order"] is None, scheme + ": order reported at h/2 only")
qs = trows["quasi-static"]
check(qs["face"]["mean_mm"] > 0 and qs["substeps"] == 0, "quasi-static differs from the dynamic reference")
trows_csv = list(csv.DictReader(open(os.path.join(out, "time_steps.csv"))))
check([r["label"] for r in trows_csv] == [r["label"] for r in seq["rows"]], "time_steps.csv: one row per run, same order")
for r in trows_csv:
    j = trows[r["label"]]
    check(abs(float(r["face_mean_mm"]) - j["face"]["mean_mm"]) <= 1e-5 * max(j["face"]["mean_mm"], 1e-12),
          "time_steps.csv row " + r["label"] + " matches summary.json")
check("## Time steps for sequences" in md, "accuracy.md has the time-step table")
if importlib.util.find_spec("matplotlib"):
    check(seq.get("png") == "time_steps.png" and os.path.getsize(os.path.join(out, "time_steps.png")) > 1000, "time_steps.png drawn")
if failures:
    print("%d check(s) failed" % len(failures))
    sys.exit(1)
