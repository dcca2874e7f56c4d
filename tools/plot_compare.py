#!/usr/bin/python3
"""Plots a `formation compare` directory: formation and tracking error over time, one line per
scenario (DIR/runs/<scenario>/metrics.csv), into DIR/plots/compare.png."""

import argparse
import csv
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_metrics(path):
    t, formation, tracking = [], [], []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            t.append(float(row["t_s"]))
            formation.append(float(row["formation_rms_m"]))
            tracking.append(float(row["tracking_rms_m"]))
    return t, formation, tracking


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("compare_dir", type=pathlib.Path)
    args = parser.parse_args(argv)
    runs = sorted(p for p in (args.compare_dir / "runs").iterdir() if (p / "metrics.csv").is_file())
    if not runs:
        print(f"plot_compare: no runs under {args.compare_dir / 'runs'}", file=sys.stderr)
        return 2
    fig, (ax_f, ax_t) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    styles = ["-", "--", ":", "-."]  # the colour cycle has 10 colours: then the line style changes
    for index, run in enumerate(runs):
        t, formation, tracking = read_metrics(run / "metrics.csv")
        style = dict(label=run.name, linewidth=1.2, linestyle=styles[(index // 10) % len(styles)])
        ax_f.semilogy(t, [max(v, 1e-12) for v in formation], **style)
        ax_t.semilogy(t, [max(v, 1e-12) for v in tracking], **style)
    ax_f.set_ylabel("formation error rms (m)")
    ax_t.set_ylabel("tracking error rms (m)")
    ax_t.set_xlabel("t (s)")
    for ax in (ax_f, ax_t):
        ax.grid(True, which="both", alpha=0.3)
    ax_f.legend(fontsize=8, ncol=2)
    ax_f.set_title(f"formation compare: {args.compare_dir.name}")
    out = args.compare_dir / "plots"
    out.mkdir(exist_ok=True)
    fig.tight_layout()
    fig.savefig(out / "compare.png", dpi=110)
    print(f"written: {out / 'compare.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
