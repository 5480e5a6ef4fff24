#!/usr/bin/python3
"""Accuracy against time of `softdeca study accuracy`: face mean vertex error against the
reference (mm) over wall milliseconds per frame, log axes, one marker per point (colour by what it
varies), the Pareto front joined and labelled.
   usage: plot_accuracy.py accuracy.csv accuracy.png [title]
          plot_accuracy.py time_steps.csv time_steps.png [title]
The second form (a CSV with a "scheme" column: the study's time steps for sequences) draws one
line per time scheme through its time steps (labelled with h), the quasi-static equilibrium as a
grey marker. Points with zero error (the reference itself) cannot sit on a log axis and are named
in the caption. Exits 3 (and draws nothing) when matplotlib is missing; the study then skips the PNG."""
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


def finish(fig, ax, xlabel, ylabel, zero):
    """Log axes, labels, title, grid, legend, the caption of the points not drawn; saves sys.argv[2]."""
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=8, loc="upper right")
    if zero:
        fig.text(0.01, 0.01, "error 0 (not drawn): " + ", ".join(zero), fontsize=7)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=120)


def plot_time_steps(rows):
    fig, ax = plt.subplots(figsize=(9, 6))
    zero = [r["label"] for r in rows if float(r["face_mean_mm"]) <= 0 or float(r["ms_per_frame"]) <= 0]
    colours = {"euler": "#1f5fbf", "bdf2": "#d9822b", "newmark": "#2b9e4a"}
    for scheme in dict.fromkeys(r["scheme"] for r in rows if r["scheme"] in colours):
        pts = sorted(((float(r["ms_per_frame"]), float(r["face_mean_mm"]), r) for r in rows
                      if r["scheme"] == scheme and r["reference"] == "0" and r["label"] not in zero), key=lambda p: p[0])
        if not pts:
            continue
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", color=colours[scheme], label=scheme, zorder=3)
        for ms, err, r in pts:
            ax.annotate("h %s ms" % r["time_step_ms"], (ms, err), textcoords="offset points", xytext=(5, 5), fontsize=7,
                        color=colours[scheme])
    for r in rows:
        if r["scheme"] == "quasi-static" and r["label"] not in zero:
            ax.scatter([float(r["ms_per_frame"])], [float(r["face_mean_mm"])], color="#555555", marker="s", s=40,
                       label="quasi-static (no inertia)", zorder=3)
    finish(fig, ax, "wall milliseconds per output frame", "skin error vs reference integration, face mean (mm)", zero)


if rows and "scheme" in rows[0]:
    plot_time_steps(rows)
    sys.exit(0)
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
finish(fig, ax, "wall milliseconds per frame (mean over the frames)", "skin error vs reference, face mean (mm)", zero)
