#!/usr/bin/python3
"""Bar chart of `softdeca eval`'s regions.csv: mean and 95th-percentile vertex error (mm) per face
region, model vs linear rig.   usage: plot_eval.py regions.csv errors.png
Exits 3 (and draws nothing) when matplotlib is missing; softdeca eval then skips the PNG."""
import csv
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit(3)

rows = list(csv.DictReader(open(sys.argv[1])))
names = [r["region"] for r in rows]
x = range(len(rows))
fig, ax = plt.subplots(figsize=(9, 4.5))
w = 0.2
series = [("linear_mean_mm", "linear rig, mean", "#bbbbbb"), ("linear_p95_mm", "linear rig, p95", "#777777"),
          ("model_mean_mm", "model, mean", "#7fb3ff"), ("model_p95_mm", "model, p95", "#1f5fbf")]
for i, (col, label, colour) in enumerate(series):
    ax.bar([k + (i - 1.5) * w for k in x], [float(r[col]) for r in rows], w, label=label, color=colour)
ax.set_xticks(list(x))
ax.set_xticklabels(names)
ax.set_ylabel("vertex error vs FEM (mm)")
ax.set_title("softdeca eval: model and linear rig against the FEM, evaluated rows")
ax.legend()
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
