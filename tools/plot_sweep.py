#!/usr/bin/env python3
"""Plot a sweep directory written by `formation sweep`: the chosen metric against the first
varied parameter, the mean over seeds with its spread (min-max band and +/- one standard
deviation), and the theoretical critical value where sweep.json gives one.

Usage: plot_sweep.py SWEEP_DIR [--metric NAME]   (writes SWEEP_DIR/plots/sweep.png)
"""
import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def fail(message):
    print(f"plot_sweep.py: error: {message}", file=sys.stderr)
    sys.exit(2)


def main():
    parser = argparse.ArgumentParser(description="Plot a formation sweep directory.")
    parser.add_argument("sweep_dir")
    parser.add_argument("--metric", default=None,
                        help="summary column to plot (default: the one in sweep.json)")
    args = parser.parse_args()
    csv_path = os.path.join(args.sweep_dir, "sweep.csv")
    meta_path = os.path.join(args.sweep_dir, "sweep.json")
    if not os.path.isfile(csv_path):
        fail(f"{csv_path} not found")
    meta = {}
    if os.path.isfile(meta_path):
        with open(meta_path) as f:
            meta = json.load(f)
    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        fail(f"{csv_path} has no rows")
    metric = args.metric or meta.get("metric", "rms_formation_error")
    if metric not in rows[0]:
        fail(f"{csv_path} has no column '{metric}' (columns: {', '.join(rows[0].keys())})")
    header = list(rows[0].keys())
    key = header[1] if len(header) > 2 and header[1] != "seed" else None
    if key is None:
        fail("the sweep varies nothing")

    groups = {}
    for r in rows:
        x = float(r[key])
        y = float(r[metric]) if r[metric] not in ("nan", "") else math.nan
        groups.setdefault(x, []).append(y)
    xs = sorted(groups)
    mean, lo, hi, sd = [], [], [], []
    for x in xs:
        ys = [y for y in groups[x] if math.isfinite(y)]
        if not ys:
            mean.append(math.nan), lo.append(math.nan), hi.append(math.nan), sd.append(math.nan)
            continue
        m = sum(ys) / len(ys)
        mean.append(m)
        lo.append(min(ys))
        hi.append(max(ys))
        sd.append(math.sqrt(sum((y - m) ** 2 for y in ys) / len(ys)))

    fig, ax = plt.subplots(figsize=(8, 5))
    ax.fill_between(xs, lo, hi, color="tab:blue", alpha=0.15, label="min-max over seeds")
    ax.errorbar(xs, mean, yerr=sd, color="tab:blue", marker="o", ms=3, capsize=2,
                label=f"mean over {meta.get('seeds', '?')} seed(s), +/- 1 sd")
    theory = meta.get("theory", {}).get("critical_delay_s")
    if theory is not None:
        ax.axvline(theory, color="tab:red", ls="--", label=f"theory: critical delay {theory:.4f} s")
    measured = meta.get("measured", {}).get("critical_delay_s")
    if measured is not None:
        ax.axvline(measured, color="tab:green", ls=":", label=f"measured: {measured:.4f} s")
    if metric == "formation_growth_rate":
        predicted = meta.get("theory", {}).get("growth_rate", {}).get("points", [])
        if predicted:
            ax.plot([p["delay_s"] for p in predicted], [p["formation_growth_rate"] for p in predicted],
                    color="tab:red", lw=1.2, label="theory: rightmost root Re W0(-lambda tau) / tau")
        ax.axhline(0.0, color="black", lw=0.8)
        ax.set_ylabel("formation error growth rate [1/s]  (< 0 converges)")
    else:
        finite = [v for v in mean if math.isfinite(v) and v > 0]
        if finite and max(finite) / min(finite) > 100:
            ax.set_yscale("log")
        ax.set_ylabel(metric)
    ax.set_xlabel(key)
    ax.set_title(f"{os.path.basename(os.path.normpath(args.sweep_dir))}: {metric} vs {key}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    os.makedirs(os.path.join(args.sweep_dir, "plots"), exist_ok=True)
    out = os.path.join(args.sweep_dir, "plots", "sweep.png")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(out)


if __name__ == "__main__":
    main()
