#!/usr/bin/python3
"""Plot one Formation run directory as paper-style figures.

Reads RUN_DIR/states.csv, RUN_DIR/metrics.csv, RUN_DIR/manifest.json and (optionally)
RUN_DIR/summary.json, and writes into RUN_DIR/plots/:

  xy.<fmt>         leader path, robot paths (actual and desired), start markers and
                   formation snapshots joined along the communication graph
  errors.<fmt>     formation RMS/max, tracking RMS and consensus disagreement vs time,
                   with the settling time from summary.json
  inputs.<fmt>     plant inputs in0/in1 per robot vs time
  consensus.<fmt>  per-robot tracking error norm |p - p_d| vs time
  controller_state.<fmt>  only if RUN_DIR/controller_state.csv exists: the controllers'
                   state (tracker.* and law.*) vs time, one panel per quantity (at most 8
                   numbers: each one per robot; more: its Euclidean norm per robot); flags
                   and quantities constant over the run are left out

Prints the path of every file written, one per line. Exits 2 on a missing run directory,
missing required file, missing CSV column or unreadable data.

Needs numpy and matplotlib: run with Debian's /usr/bin/python3.
"""

import argparse
import csv
import json
import math
import os
import sys

try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
except ImportError as exc:  # pragma: no cover - depends on the interpreter
    sys.stderr.write(
        "plot_run.py: %s\nplot_run.py needs numpy and matplotlib; run it with /usr/bin/python3\n"
        % exc
    )
    sys.exit(1)

STATES_COLUMNS = ["step", "t_s", "robot", "x_m", "y_m", "xd_m", "yd_m", "in0", "in1"]
METRICS_COLUMNS = [
    "step",
    "t_s",
    "leader_x_m",
    "leader_y_m",
    "formation_rms_m",
    "formation_max_m",
    "tracking_rms_m",
    "consensus_disagreement_m",
]
DPI = 150
LOG_DECADES = 2.0  # use a log y axis if positive data spans more than this many decades


class InputError(Exception):
    """A problem with the run directory; reported on stderr with exit status 2."""


# --------------------------------------------------------------------------- loading


def require_file(run_dir, name):
    path = os.path.join(run_dir, name)
    if not os.path.isfile(path):
        raise InputError("required file missing: %s" % path)
    return path


def load_csv(path, required):
    """Loads the required columns of a numeric CSV with a header line.

    Returns {column name: 1-D float array}. Extra columns are ignored.
    """
    with open(path, newline="", encoding="utf-8-sig") as f:
        header_line = f.readline()
    if not header_line.strip():
        raise InputError("%s: empty file (no header line)" % path)
    header = [h.strip() for h in next(csv.reader([header_line]))]
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError(
            "%s: missing required column%s: %s (header has: %s)"
            % (path, "s" if len(missing) > 1 else "", ", ".join(missing), ", ".join(header))
        )
    usecols = [header.index(c) for c in required]
    try:
        data = np.loadtxt(
            path, delimiter=",", skiprows=1, usecols=usecols, ndmin=2, dtype=float,
            encoding="utf-8",
        )
    except ValueError as exc:
        raise InputError("%s: cannot parse numeric data: %s" % (path, exc))
    if data.shape[0] == 0:
        raise InputError("%s: no data rows" % path)
    return {c: data[:, k] for k, c in enumerate(required)}


def load_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError) as exc:
        raise InputError("%s: cannot read JSON: %s" % (path, exc))


class Run:
    """Everything the plots need, with per-robot series sorted by time."""

    def __init__(self, run_dir):
        if not os.path.isdir(run_dir):
            raise InputError("run directory not found: %s" % run_dir)
        states_path = require_file(run_dir, "states.csv")
        metrics_path = require_file(run_dir, "metrics.csv")
        manifest_path = require_file(run_dir, "manifest.json")

        self.manifest = load_json(manifest_path)
        if not isinstance(self.manifest, dict):
            raise InputError("%s: expected a JSON object" % manifest_path)
        self.name = str(self.manifest.get("name", os.path.basename(os.path.abspath(run_dir))))

        summary_path = os.path.join(run_dir, "summary.json")
        self.summary = {}
        if os.path.isfile(summary_path):
            summary = load_json(summary_path)
            if isinstance(summary, dict):
                self.summary = summary
        else:
            sys.stderr.write("plot_run.py: note: %s not found; no settling time drawn\n"
                             % summary_path)

        s = load_csv(states_path, STATES_COLUMNS)
        m = load_csv(metrics_path, METRICS_COLUMNS)

        # Metrics: sort by time.
        order = np.argsort(m["t_s"], kind="stable")
        self.metrics = {k: v[order] for k, v in m.items()}

        # States: split per robot, each sorted by time.
        robot_col = s["robot"]
        if not np.all(np.isfinite(robot_col)) or np.any(robot_col != np.round(robot_col)):
            raise InputError("%s: column 'robot' must hold integer ids" % states_path)
        robot_col = robot_col.astype(np.int64)
        order = np.lexsort((s["t_s"], robot_col))
        robot_sorted = robot_col[order]
        self.robot_ids = [int(r) for r in np.unique(robot_sorted)]
        bounds = np.searchsorted(robot_sorted, self.robot_ids + [self.robot_ids[-1] + 1])
        self.robots = {}
        for k, rid in enumerate(self.robot_ids):
            idx = order[bounds[k]:bounds[k + 1]]
            self.robots[rid] = {c: s[c][idx] for c in STATES_COLUMNS if c != "robot"}

        self.edges = self._undirected_edges()
        self.input_labels, self.input_legend_suffix = self._input_labels()
        self.input_channels = self._input_channels()

    def _undirected_edges(self):
        edges = set()
        for e in self.manifest.get("edges", []) or []:
            try:
                i, j = int(e[0]), int(e[1])
            except (TypeError, ValueError, IndexError):
                continue
            if i != j and i in self.robots and j in self.robots:
                edges.add((min(i, j), max(i, j)))
        return sorted(edges)

    def _input_channels(self):
        """1 when every robot's plant has a single input (the roller-racer's joint torque: in1
        is always 0), else 2."""
        counts = [len(r["input_names"]) for r in self.manifest.get("robots", []) or []
                  if isinstance(r, dict) and isinstance(r.get("input_names"), list)]
        return 1 if counts and max(counts) == 1 else 2

    def _input_labels(self):
        """Returns ([ylabel for in0, ylabel for in1], {robot id: legend suffix})."""
        names = {}
        for r in self.manifest.get("robots", []) or []:
            if isinstance(r, dict) and "id" in r and isinstance(r.get("input_names"), list):
                try:
                    names[int(r["id"])] = [str(n) for n in r["input_names"]]
                except (TypeError, ValueError):
                    continue
        per_robot = [tuple(names.get(rid, ())) for rid in self.robot_ids]
        first = self.robot_ids[0]
        if len(set(per_robot)) == 1 and first in names:
            base = names[first]
            labels = [pretty_quantity(base[k]) if k < len(base) else "input %d" % k
                      for k in range(2)]
            return labels, {}
        labels = ["input 0", "input 1"]
        suffix = {}
        for rid in self.robot_ids:
            n = names.get(rid)
            suffix[rid] = [" (%s)" % pretty_quantity(n[k]) if n and k < len(n) else ""
                           for k in range(2)]
        return labels, suffix


UNIT_SUFFIXES = [  # longest first
    ("radps2", "rad/s²"),
    ("radps", "rad/s"),
    ("mps2", "m/s²"),
    ("mps", "m/s"),
    ("Nm", "N·m"),
    ("rad", "rad"),
    ("deg", "deg"),
    ("N", "N"),
    ("V", "V"),
    ("A", "A"),
    ("m", "m"),
    ("s", "s"),
]


def pretty_quantity(name):
    """'Omega_radps' -> 'Omega [rad/s]'; names without a known unit suffix are kept."""
    base, sep, unit = name.rpartition("_")
    if sep and base:
        for suffix, text in UNIT_SUFFIXES:
            if unit == suffix:
                return "%s [%s]" % (base.replace("_", " "), text)
    return name


# --------------------------------------------------------------------------- helpers


def robot_colours(n):
    cmap = plt.get_cmap("tab10" if n <= 10 else "tab20" if n <= 20 else "viridis")
    if n <= 20:
        return [cmap(k % cmap.N) for k in range(n)]
    return [cmap(x) for x in np.linspace(0.0, 0.95, n)]


def nearest_index(t_sorted, t):
    """Index of the sample of t_sorted closest to time t."""
    k = int(np.searchsorted(t_sorted, t))
    if k <= 0:
        return 0
    if k >= len(t_sorted):
        return len(t_sorted) - 1
    return k if abs(t_sorted[k] - t) < abs(t - t_sorted[k - 1]) else k - 1


def snapshot_times(t0, t1, n):
    if n <= 0:
        return []
    if n == 1 or t1 <= t0:
        return [t1]
    return list(np.linspace(t0, t1, n))


def prepare_log(series):
    """Decides on a log y axis; returns (use_log, series with zeros clipped if log)."""
    finite = [y[np.isfinite(y)] for y in series]
    pos = np.concatenate([y[y > 0] for y in finite]) if finite else np.array([])
    if pos.size == 0:
        return False, series
    hi = float(pos.max())
    lo = max(float(pos.min()), hi * 1e-12)  # keep exact-zero convergence from dominating
    if hi / lo <= 10.0 ** LOG_DECADES:
        return False, series
    return True, [np.where(np.isfinite(y), np.maximum(y, lo), y) for y in series]


def finish(ax):
    ax.grid(True, which="major", alpha=0.35)
    if ax.get_yscale() == "log":
        ax.grid(True, which="minor", alpha=0.12)


def save(fig, out_dir, stem, formats, written):
    for fmt in formats:
        path = os.path.join(out_dir, "%s.%s" % (stem, fmt))
        fig.savefig(path, dpi=DPI, bbox_inches="tight")
        written.append(path)
        print(path, flush=True)
    plt.close(fig)


# --------------------------------------------------------------------------- plots


def plot_xy(run, n_snapshots):
    fig, ax = plt.subplots(figsize=(7.5, 6.0))
    colours = robot_colours(len(run.robot_ids))
    m = run.metrics
    ax.plot(m["leader_x_m"], m["leader_y_m"], "k--", lw=1.4, label="leader", zorder=3)

    for c, rid in zip(colours, run.robot_ids):
        r = run.robots[rid]
        ax.plot(r["xd_m"], r["yd_m"], "-", color=c, lw=0.8, alpha=0.35, zorder=1)
        ax.plot(r["x_m"], r["y_m"], "-", color=c, lw=1.5, label="robot %d" % rid, zorder=2)
        ax.plot(r["x_m"][0], r["y_m"][0], "s", ms=6, mfc="white", mec=c, mew=1.6, zorder=4)

    t_all = np.concatenate([run.robots[rid]["t_s"] for rid in run.robot_ids])
    t_lo, t_hi = float(np.nanmin(t_all)), float(np.nanmax(t_all))
    times = snapshot_times(t_lo, t_hi, n_snapshots)
    for t in times:
        pos = {}
        for rid in run.robot_ids:
            r = run.robots[rid]
            k = nearest_index(r["t_s"], t)
            pos[rid] = (r["x_m"][k], r["y_m"][k])
        for i, j in run.edges:
            ax.plot([pos[i][0], pos[j][0]], [pos[i][1], pos[j][1]], "-", color="0.35",
                    lw=0.9, alpha=0.8, zorder=5)
        for c, rid in zip(colours, run.robot_ids):
            ax.plot(*pos[rid], "o", ms=5.5, mfc=c, mec="k", mew=0.6, zorder=6)
        kl = nearest_index(m["t_s"], t)
        lx, ly = m["leader_x_m"][kl], m["leader_y_m"][kl]
        ax.plot(lx, ly, "*", ms=12, mfc="gold", mec="k", mew=0.7, zorder=7)
        ax.annotate("t = %.3g s" % t, (lx, ly), textcoords="offset points", xytext=(6, 6),
                    fontsize=7, color="0.2", zorder=8,
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.7))

    handles, labels = ax.get_legend_handles_labels()
    handles += [
        Line2D([], [], color="0.4", lw=0.8, alpha=0.5, label="desired paths (faint)"),
        Line2D([], [], ls="", marker="s", mfc="white", mec="0.3", label="start"),
    ]
    if times:
        handles += [
            Line2D([], [], color="0.35", lw=0.9, marker="o", mfc="0.6", mec="k", ms=5,
                   label="formation snapshot (graph edges)"),
            Line2D([], [], ls="", marker="*", ms=11, mfc="gold", mec="k",
                   label="leader at snapshot"),
        ]
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("%s: trajectories in the plane" % run.name)
    finish(ax)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
              frameon=True)
    return fig


def settling_time(summary):
    v = summary.get("settling_time_s")
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        return None
    return float(v)


def plot_errors(run):
    m = run.metrics
    t = m["t_s"]
    spec = [
        ("formation_rms_m", "formation error (RMS)", dict(color="C0", lw=1.6)),
        ("formation_max_m", "formation error (max)", dict(color="C0", lw=1.0, ls="--")),
        ("tracking_rms_m", "tracking error (RMS)", dict(color="C3", lw=1.4)),
        ("consensus_disagreement_m", "consensus disagreement", dict(color="C2", lw=1.4,
                                                                     ls="-.")),
    ]
    use_log, ys = prepare_log([m[k] for k, _, _ in spec])
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    for y, (_, label, style) in zip(ys, spec):
        ax.plot(t, y, label=label, **style)
    ts = settling_time(run.summary)
    if ts is not None:
        ax.axvline(ts, color="k", ls=":", lw=1.2, label="settling time = %.3g s" % ts)
    if use_log:
        ax.set_yscale("log")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("error [m]")
    ax.set_title("%s: formation, tracking and consensus errors" % run.name)
    if t[-1] > t[0]:
        ax.set_xlim(t[0], t[-1])
    finish(ax)
    ax.legend(fontsize=8, loc="best")
    return fig


def plot_inputs(run):
    colours = robot_colours(len(run.robot_ids))
    channels = run.input_channels
    fig, axes = plt.subplots(channels, 1, figsize=(7.0, 2.8 * channels + 0.4 * (channels == 1)),
                             sharex=True, squeeze=False)
    axes = axes[:, 0]
    for ch, ax in enumerate(axes):
        col = "in%d" % ch
        for c, rid in zip(colours, run.robot_ids):
            r = run.robots[rid]
            suffix = run.input_legend_suffix.get(rid, ["", ""])[ch]
            ax.plot(r["t_s"], r[col], color=c, lw=1.2, label="robot %d%s" % (rid, suffix))
        ax.set_ylabel(run.input_labels[ch])
        finish(ax)
    axes[0].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    if run.input_legend_suffix and channels > 1:
        axes[1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    axes[-1].set_xlabel("time t [s]")
    axes[0].set_title("%s: plant inputs" % run.name)
    return fig


def plot_consensus(run):
    colours = robot_colours(len(run.robot_ids))
    errs = []
    for rid in run.robot_ids:
        r = run.robots[rid]
        errs.append(np.hypot(r["x_m"] - r["xd_m"], r["y_m"] - r["yd_m"]))
    use_log, errs = prepare_log(errs)
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    for c, rid, e in zip(colours, run.robot_ids, errs):
        ax.plot(run.robots[rid]["t_s"], e, color=c, lw=1.3, label="robot %d" % rid)
    if use_log:
        ax.set_yscale("log")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(r"$\|p_i - p_i^d\|$ [m]")
    ax.set_title("%s: per-robot tracking error" % run.name)
    finish(ax)
    ax.legend(fontsize=8, loc="best", ncol=1 if len(run.robot_ids) <= 8 else 2)
    return fig


def load_controller_state(path):
    """{base name: {robot: (t array, values (T, k) array, component names)}} from the long
    format step,t_s,robot,variable,value; base name = variable without its [i][j] index."""
    raw = {}
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header != ["step", "t_s", "robot", "variable", "value"]:
            raise InputError("%s: unexpected header %s" % (path, header))
        for row in reader:
            if len(row) != 5:
                raise InputError("%s: row %s has %d fields, expected 5" % (path, row, len(row)))
            var = row[3]
            if not (var.startswith("tracker.") or var.startswith("law.")):
                continue
            base = var.split("[", 1)[0]
            try:
                t, robot, value = float(row[1]), int(row[2]), float(row[4])
            except ValueError as exc:
                raise InputError("%s: %s" % (path, exc))
            raw.setdefault(base, {}).setdefault(robot, {}).setdefault(var, []).append((t, value))
    groups = {}
    for base, robots in raw.items():
        groups[base] = {}
        for robot, comps in robots.items():
            names = list(comps)
            t = np.array([tv[0] for tv in comps[names[0]]])
            vals = np.array([[tv[1] for tv in comps[n]] for n in names]).T
            groups[base][robot] = (t, vals, names)
    return groups


def plot_controller_state(run, groups, max_panels=8):
    shown = []
    for base, robots in groups.items():
        vals = np.concatenate([v for _, v, _ in robots.values()])
        if vals.size == 0 or np.all(vals == vals[0]):
            continue  # constant over the run (flags, unused parts)
        if np.all(np.isin(vals, (0.0, 1.0))):
            continue  # a flag
        shown.append(base)
    if not shown:
        return None
    omitted = len(shown) - max_panels
    shown = shown[:max_panels]
    robot_ids = sorted({r for b in shown for r in groups[b]})
    colours = dict(zip(robot_ids, robot_colours(len(robot_ids))))
    fig, axes = plt.subplots(len(shown), 1, figsize=(7.0, 1.9 * len(shown) + 0.8),
                             sharex=True, squeeze=False)
    for ax, base in zip(axes[:, 0], shown):
        k = None
        for rid in robot_ids:
            if rid not in groups[base]:
                continue
            t, vals, names = groups[base][rid]
            k = vals.shape[1]
            if k <= 8:
                for c in range(k):
                    ax.plot(t, vals[:, c], color=colours[rid], lw=0.9,
                            label="robot %d" % rid if c == 0 else None)
            else:
                ax.plot(t, np.linalg.norm(vals, axis=1), color=colours[rid], lw=1.2,
                        label="robot %d" % rid)
        label = base if k is not None and k <= 8 else "|%s| (%d numbers)" % (base, k)
        ax.set_ylabel(label, fontsize=8)
        finish(ax)
    axes[0, 0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    axes[-1, 0].set_xlabel("time t [s]")
    title = "%s: controller state" % run.name
    if omitted > 0:
        title += " (first %d quantities; %d more in controller_state.csv)" % (max_panels, omitted)
    axes[0, 0].set_title(title)
    return fig


# --------------------------------------------------------------------------- main


def parse_formats(text):
    formats = [f.strip().lower().lstrip(".") for f in text.split(",") if f.strip()]
    if not formats:
        raise InputError("--formats: no format given")
    supported = plt.figure().canvas.get_supported_filetypes()
    plt.close("all")
    bad = [f for f in formats if f not in supported]
    if bad:
        raise InputError("--formats: unsupported format(s) %s (supported: %s)"
                         % (", ".join(bad), ", ".join(sorted(supported))))
    return list(dict.fromkeys(formats))


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="Plot a Formation run directory. Reads states.csv, metrics.csv and "
        "manifest.json (required) and summary.json (optional: settling time), and writes "
        "xy, errors, inputs and consensus figures into RUN_DIR/plots/, printing the path "
        "of each file written. Exits 2 if RUN_DIR or a required file is missing, or a "
        "CSV lacks a required column or cannot be parsed.",
    )
    parser.add_argument("run_dir", metavar="RUN_DIR", help="run directory written by the "
                        "Formation program")
    parser.add_argument("--formats", default="png", help="comma-separated output "
                        "formats, e.g. 'png' or 'png,pdf' (default: png)")
    parser.add_argument("--snapshots", type=int, default=5, help="number of formation "
                        "snapshots on the XY plot, evenly spaced in time from the first to "
                        "the last recorded step inclusive; 1 = last step only, 0 = none "
                        "(default: 5)")
    args = parser.parse_args(argv)
    if args.snapshots < 0:
        parser.error("--snapshots must be >= 0")

    plt.rcParams.update({
        "agg.path.chunksize": 20000,  # allow very long lines (large runs) in Agg
        "font.size": 10,
        "axes.titlesize": 11,
        "legend.framealpha": 0.9,
    })
    try:
        formats = parse_formats(args.formats)
        run = Run(args.run_dir)
        out_dir = os.path.join(args.run_dir, "plots")
        os.makedirs(out_dir, exist_ok=True)
    except InputError as exc:
        sys.stderr.write("plot_run.py: error: %s\n" % exc)
        return 2
    except OSError as exc:
        sys.stderr.write("plot_run.py: error: %s\n" % exc)
        return 2

    written = []
    save(plot_xy(run, args.snapshots), out_dir, "xy", formats, written)
    save(plot_errors(run), out_dir, "errors", formats, written)
    save(plot_inputs(run), out_dir, "inputs", formats, written)
    save(plot_consensus(run), out_dir, "consensus", formats, written)
    state_path = os.path.join(args.run_dir, "controller_state.csv")
    if os.path.isfile(state_path):
        try:
            fig = plot_controller_state(run, load_controller_state(state_path))
        except InputError as exc:
            sys.stderr.write("plot_run.py: error: %s\n" % exc)
            return 2
        if fig is not None:
            save(fig, out_dir, "controller_state", formats, written)
    return 0


if __name__ == "__main__":
    sys.exit(main())
