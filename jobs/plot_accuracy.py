#!/usr/bin/python3
"""Accuracy against time of `softdeca study accuracy`: face mean vertex error against the
reference (mm) over wall milliseconds per frame, log axes, one marker per point (colour by what it
varies), the Pareto front joined and labelled.
   usage: plot_accuracy.py accuracy.csv accuracy.png [title]
Points with zero error (the reference itself) cannot sit on a log axis and are named in the
caption. Exits 3 (and draws nothing) when matplotlib is missing; the study then skips the PNG."""
import csv
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit(3)

rows = list(csv.DictReader(open(sys.argv[1])))
title = sys.argv[3] if len(sys.argv) > 3 else "softdeca study accuracy"
colours = {"resolution": "#1f5fbf", "tolerance": "#d9822b", "linear_solver": "#7a4fbf", "skin_detail": "#8fb3df",
           "rig": "#555555", "network": "#2b9e4a", "reference": "#000000"}
fig, ax = plt.subplots(figsize=(9, 6))
shown, zero = [], []
for r in rows:
    ms, err = float(r["ms_per_frame"]), float(r["face_mean_mm"])
    if err <= 0 or ms <= 0:
        zero.append(r["label"])
        continue
    shown.append((ms, err, r))
seen = set()
for ms, err, r in shown:
    f = r["factor"]
    ax.scatter([ms], [err], color=colours.get(f, "#999999"), s=36, zorder=3,
               label=f if f not in seen else None, marker="o" if r["kind"] != "fem-no-detail" else "s")
    seen.add(f)
front = sorted((p for p in shown if p[2]["pareto"] == "1"), key=lambda p: p[0])
if front:
    ax.step([p[0] for p in front], [p[1] for p in front], where="post", color="#c0392b", lw=1.2, zorder=2,
            label="Pareto front")
    for ms, err, r in front:
        ax.scatter([ms], [err], facecolors="none", edgecolors="#c0392b", s=120, lw=1.5, zorder=4)
        ax.annotate(r["label"], (ms, err), textcoords="offset points", xytext=(6, 6), fontsize=8, color="#c0392b")
for ms, err, r in shown:
    if r["pareto"] != "1":
        ax.annotate(r["label"], (ms, err), textcoords="offset points", xytext=(5, -10), fontsize=6.5, color="#666666")
ax.set_xscale("log")
ax.set_yscale("log")
ax.set_xlabel("wall milliseconds per frame (mean over the frames)")
ax.set_ylabel("skin error vs reference, face mean (mm)")
ax.set_title(title, fontsize=9)
ax.grid(True, which="both", alpha=0.25)
ax.legend(fontsize=8, loc="upper right")
if zero:
    fig.text(0.01, 0.01, "error 0 (not drawn): " + ", ".join(zero), fontsize=7)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=120)
