#!/usr/bin/python3
"""Cost of the distributed system against the robot count N: a CSV and one PNG per figure.

For every N (default 4, 10, 20, 50, 100) it runs, one after the other, the N-robot scenario of
bench_run.py (robot_overrides()) once in lockstep (--steps, default 3000), the bare Fast DDS
reference at the same N (bench/bare_lockstep.py) and once in realtime (--realtime-seconds,
default 20 s, at 100 Hz below N = 50 and 20 Hz from N = 50). Per run:

  matched_s         summary launch_to_matched_s (bare: launch -> every process ready)
  steps_per_s       summary steps_per_s (lockstep), the bare monitor's steps/s
  deadline_miss_ratio, latency_p99_s   summary (realtime)
  cpu_s             user + sys of all processes of the run, start-up and teardown included:
                    RUSAGE_CHILDREN before and after the `formation run` (which reaps its
                    children); cpu_ms_per_step = cpu_s / steps (lockstep, bare) and
                    cpu_cores = cpu_s / command wall time (realtime)
  pss_kib_mean, pss_kib_max   summary, per process, at the end of the run
  neighbour_samples_per_s     summary neighbour_samples_received (agent_state samples the
                    agents took from their in-neighbours) / summary wall_time_s (the monitor's
                    time from start to the last step)
  samples_per_s_pattern       (lockstep) every DDS sample of the pattern per step, 4 N + (2 N + 1)
                    / 16 on a ring of N >= 3 (N plant states to the agents, 2 N agent states, N
                    commands to the plants; per 16-step batch the leader's to N agents + the
                    monitor and N agents' records to the monitor), x steps/s

A run that fails (non-zero exit, timeout, e.g. N = 100 which does not start today) is a row with
its exit code and error line, not the end of the script. Files in --out (default bench/out/):
cost_curve.csv and steps_per_s.png, matched_s.png, deadline_miss_ratio.png, latency_p99.png,
cpu.png, pss.png, messages_per_s.png.

Usage: /usr/bin/python3 bench/cost_curve.py [--robots 4,10,20,50,100] [--steps 3000]
           [--realtime-seconds 20] [--out bench/out] [--no-bare] [--timeout 300]
           [--delivery best-effort|reliable]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import random
import shutil
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bare_lockstep  # noqa: E402
import bench_run  # noqa: E402

COLUMNS = [
    "robots",
    "lockstep_exit", "lockstep_error", "lockstep_matched_s", "steps_per_s", "lockstep_wall_s",
    "lockstep_cpu_s", "cpu_ms_per_step", "lockstep_pss_kib_mean", "lockstep_pss_kib_max",
    "lockstep_neighbour_samples_per_s", "samples_per_s_pattern", "lockstep_resends",
    "bare_exit", "bare_error", "bare_steps_per_s", "bare_matched_s", "bare_cpu_s", "bare_cpu_ms_per_step",
    "realtime_hz", "realtime_exit", "realtime_error", "realtime_matched_s", "deadline_miss_ratio",
    "latency_p99_s", "realtime_wall_s", "realtime_cpu_s", "cpu_cores", "realtime_pss_kib_mean",
    "realtime_pss_kib_max", "realtime_neighbour_samples_per_s",
]


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def num(d: dict, key: str) -> float | None:
    v = d.get(key)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


BATCH_STEPS = 16  # process/lockstep.hpp kBatchSteps


def pattern_samples_per_step(n: int) -> float:
    """DDS samples delivered per lockstep step; the ring has min(2, N - 1) in-neighbours. The
    leader's states and the monitor's records travel in batches of BATCH_STEPS steps."""
    return n + n * min(2, n - 1) + n + ((n + 1) + n) / BATCH_STEPS


def formation_run(mode: str, n: int, args, domain: int, work: Path) -> dict:
    """One `formation run`; returns the row fields of that mode (prefix lockstep_ / realtime_)."""
    out = work / f"{mode}-n{n}-d{domain}"
    if mode == "lockstep":
        dt, duration = args.dt, args.steps * args.dt
    else:
        dt, duration = bench_run.realtime_dt_s(n, args.dt), args.realtime_seconds
    r = bench_run.run_capture(bench_run.command_for(mode, n, duration, dt, domain, out,
                                                    delivery=args.delivery), args.timeout)
    summary: dict = {}
    try:
        summary = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        pass
    code = "timeout" if r["code"] is None else r["code"]
    error = "" if r["code"] == 0 else bench_run.error_line(r["stderr"] + "\n" + r["stdout"]) or "no output"
    if r["code"] is None:
        error = f"timed out after {args.timeout:g} s; " + error
    monitor_wall = num(summary, "wall_time_s")
    received = num(summary, "neighbour_samples_received")
    nb_rate = received / monitor_wall if received is not None and monitor_wall else None
    p = mode + "_"
    row = {p + "exit": code, p + "error": error, p + "matched_s": num(summary, "launch_to_matched_s"),
           p + "wall_s": r["wall_s"], p + "cpu_s": r["cpu_s"], p + "pss_kib_mean": num(summary, "pss_kib_mean"),
           p + "pss_kib_max": num(summary, "pss_kib_max"), p + "neighbour_samples_per_s": nb_rate}
    if mode == "lockstep":
        sps = num(summary, "steps_per_s") if r["code"] == 0 else None
        steps = num(summary, "steps")
        row.update(steps_per_s=sps, lockstep_resends=num(summary, "lockstep_resends"),
                   cpu_ms_per_step=1e3 * r["cpu_s"] / steps if r["code"] == 0 and steps else None,
                   samples_per_s_pattern=pattern_samples_per_step(n) * sps if sps else None)
    else:
        ok = r["code"] == 0
        row.update(realtime_hz=1.0 / dt, deadline_miss_ratio=num(summary, "deadline_miss_ratio") if ok else None,
                   latency_p99_s=num(summary, "latency_p99_s") if ok else None,
                   cpu_cores=r["cpu_s"] / r["wall_s"] if ok and r["wall_s"] > 0 else None)
    keep = args.keep or r["code"] != 0
    if keep:
        row["_kept"] = str(out)
    else:
        shutil.rmtree(out, ignore_errors=True)
    return row


def bare(n: int, args, domain: int) -> dict:
    try:
        r = bare_lockstep.run_bare(n, args.steps, domain, timeout_s=args.timeout,
                                   delivery=args.delivery)
    except bare_lockstep.BareFailed as e:
        log(str(e))
        return {"bare_exit": "failed", "bare_error": e.reason}
    return {"bare_exit": 0, "bare_error": "", "bare_steps_per_s": float(r["steps_per_s"]),
            "bare_matched_s": float(r["matched_s"]), "bare_cpu_s": r["cpu_s"],
            "bare_cpu_ms_per_step": 1e3 * r["cpu_s"] / r["steps"] if r["steps"] else None}


def cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def plot(rows: list[dict], out: Path) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import ticker

    ns = [r["robots"] for r in rows]

    def series(key: str, scale: float = 1.0) -> list[float]:
        return [scale * r[key] if r.get(key) is not None else math.nan for r in rows]

    figures = [
        ("steps_per_s.png", "lockstep throughput", "steps/s",
         [("formation run", "steps_per_s", 1.0), ("bare Fast DDS reference", "bare_steps_per_s", 1.0)], True),
        ("matched_s.png", "launch to all matched", "s",
         [("lockstep", "lockstep_matched_s", 1.0), ("realtime", "realtime_matched_s", 1.0),
          ("bare", "bare_matched_s", 1.0)], False),
        ("deadline_miss_ratio.png", "realtime deadline-miss ratio (100 Hz below N = 50, 20 Hz from 50)",
         "misses / ticks", [("realtime", "deadline_miss_ratio", 1.0)], False),
        ("latency_p99.png", "realtime end-to-end latency p99", "ms", [("realtime", "latency_p99_s", 1e3)], False),
        ("cpu.png", "CPU (user + sys, all processes)", "CPU ms per lockstep step / CPU cores x 100 (realtime)",
         [("lockstep, ms per step", "cpu_ms_per_step", 1.0), ("bare, ms per step", "bare_cpu_ms_per_step", 1.0),
          ("realtime, cores x 100", "cpu_cores", 100.0)], True),
        ("pss.png", "PSS per process at the end of the run", "MiB",
         [("lockstep mean", "lockstep_pss_kib_mean", 1 / 1024), ("lockstep max", "lockstep_pss_kib_max", 1 / 1024),
          ("realtime mean", "realtime_pss_kib_mean", 1 / 1024), ("realtime max", "realtime_pss_kib_max", 1 / 1024)],
         False),
        ("messages_per_s.png", "messages per second", "samples/s",
         [("lockstep: neighbour samples received / monitor wall", "lockstep_neighbour_samples_per_s", 1.0),
          ("lockstep: all samples of the pattern, (4N + (2N+1)/16) x steps/s", "samples_per_s_pattern", 1.0),
          ("realtime: neighbour samples received / monitor wall", "realtime_neighbour_samples_per_s", 1.0)], True),
    ]
    written = []
    for name, title, ylabel, lines, logy in figures:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        drawn = False
        for label, key, scale in lines:
            ys = series(key, scale)
            if any(not math.isnan(y) for y in ys):
                ax.plot(ns, ys, marker="o", label=label)
                drawn = True
        failed = [r["robots"] for r in rows if r.get("lockstep_exit") not in (0, None) or
                  r.get("realtime_exit") not in (0, None)]
        if failed:
            title += f"\n(failed runs at N = {', '.join(map(str, failed))})"
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("robots N")
        ax.set_ylabel(ylabel)
        ax.set_xscale("log")
        ax.set_xticks(ns)
        ax.set_xticklabels([str(n) for n in ns])
        ax.minorticks_off()
        if logy and drawn:
            ax.set_yscale("log")
            plain = ticker.FuncFormatter(lambda v, _: f"{v:g}")
            ax.yaxis.set_major_formatter(plain)
            ax.yaxis.set_minor_formatter(plain)
        if drawn:
            ax.legend(fontsize=8)
        else:
            ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes)
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", type=bench_run.parse_robots, default=[4, 10, 20, 50, 100],
                    help="comma-separated robot counts (default 4,10,20,50,100)")
    ap.add_argument("--steps", type=int, default=3000, help="lockstep and bare steps (default 3000)")
    ap.add_argument("--dt", type=float, default=0.01, help="time step in s (default 0.01; realtime 0.05 from N = 50)")
    ap.add_argument("--realtime-seconds", type=float, default=20.0, help="realtime run length (default 20 s)")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds before a run is stopped (default 300)")
    ap.add_argument("--out", default=str(bench_run.ROOT / "bench" / "out"), help="output directory (default bench/out)")
    ap.add_argument("--no-bare", action="store_true", help="skip the bare reference")
    ap.add_argument("--delivery", choices=("best-effort", "reliable"), default="best-effort",
                    help="lockstep data QoS of the runs and the bare reference (default best-effort)")
    ap.add_argument("--keep", action="store_true", help="keep every run directory (failed ones are always kept)")
    args = ap.parse_args()
    if args.steps < 1 or args.dt <= 0 or args.realtime_seconds <= 0 or args.timeout <= 0:
        ap.error("--steps, --dt, --realtime-seconds and --timeout must be positive")

    bench_run.ensure_built()
    if not args.no_bare:
        bare_lockstep.ensure_built()
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="formation-cost_curve-"))
    domains = list(bench_run.DOMAIN_RANGE)
    start = random.randrange(len(domains))
    next_domain = iter(domains[(start + i) % len(domains)] for i in range(10**6))
    log(f"cost_curve: N = {','.join(map(str, args.robots))}; run directories in {work}; output in {out}")

    rows: list[dict] = []
    kept: list[str] = []
    csv_path = out / "cost_curve.csv"
    try:
        for n in args.robots:
            row: dict = {"robots": n}
            ls = formation_run("lockstep", n, args, next(next_domain), work)
            row.update(ls)
            log(f"N = {n} lockstep: exit {ls['lockstep_exit']}, {cell(ls.get('steps_per_s')) or 'n/a'} steps/s, "
                f"matched {cell(ls['lockstep_matched_s']) or 'n/a'} s, cpu {ls['lockstep_cpu_s']:.1f} s"
                + (f"; {ls['lockstep_error']}" if ls["lockstep_error"] else ""))
            if not args.no_bare:
                b = bare(n, args, next(next_domain))
                row.update(b)
                log(f"N = {n} bare: {cell(b.get('bare_steps_per_s')) or b['bare_error']} steps/s")
            rt = formation_run("realtime", n, args, next(next_domain), work)
            row.update(rt)
            log(f"N = {n} realtime {rt['realtime_hz']:g} Hz: exit {rt['realtime_exit']}, miss ratio "
                f"{cell(rt.get('deadline_miss_ratio')) or 'n/a'}, p99 {cell(rt.get('latency_p99_s')) or 'n/a'} s, "
                f"cpu {rt['realtime_cpu_s']:.1f} s" + (f"; {rt['realtime_error']}" if rt["realtime_error"] else ""))
            for part in (ls, rt):
                if "_kept" in part:
                    kept.append(part["_kept"])
            rows.append(row)
            with open(csv_path, "w", newline="") as f:  # rewritten after every N: a partial curve survives
                w = csv.writer(f)
                w.writerow(COLUMNS)
                for r in rows:
                    w.writerow([cell(r.get(c)) for c in COLUMNS])
    except KeyboardInterrupt:
        log("cost_curve: interrupted; plotting what was measured")
    if not rows:
        return 1
    pngs = plot(rows, out)
    log(f"cost_curve: wrote {csv_path} and {', '.join(p.name for p in pngs)}")
    log("  messages/s = summary neighbour_samples_received / summary wall_time_s (monitor); "
        "samples_per_s_pattern = (4 N + (2 N + 1) / 16) x steps/s (ring, N >= 3)")
    if kept:
        log("  run directories kept: " + ", ".join(kept))
    if not kept:
        shutil.rmtree(work, ignore_errors=True)
    failed = [r for r in rows if r.get("lockstep_exit") != 0 or r.get("realtime_exit") != 0
              or r.get("bare_exit") not in (0, None)]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
