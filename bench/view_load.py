#!/usr/bin/python3
"""Does the live view keep up? For each N (default 20, 100) it runs the benchmark scenario of
bench/bench_run.py (N robots on a ring) with `--view`, opens the page in headless Chromium and,
over a window of wall time while the run goes, measures:

  frames/s    frames the page received per second (the monitor publishes at most 15 Hz, and
              at most one per step it measures)
  render ms   the page's draw time per frame (mean and max: XY view, plot, tables)
  frame KiB   the size of one frame on the wire (the JSON of /api/stream)
  run         lockstep: steps/s with the view, and without it right after (same N);
              realtime: the deadline miss ratio with the view, and without it

and prints a markdown table; `--replay` also plays a `formation sim` run of each N in
`formation view` at 1x (the page alone, without the run's processes on the cores). Domains
130-140 (the bench range of bench_run.py).

Usage: /usr/bin/python3 bench/view_load.py [--robots 20,100] [--mode lockstep|realtime]
           [--dt 0.01] [--window 10] [--seconds 60] [--replay] [--keep]
"""
import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT / "tests" / "view"))
import bench_run  # noqa: E402
import test_view_browser as tvb  # noqa: E402


def run_figure(run_dir, mode):
    s = json.load(open(run_dir / "summary.json"))
    return s.get("steps_per_s") if mode == "lockstep" else s.get("deadline_miss_ratio")


def measure_page(d, url, window_s, play=False):
    """Opens url and measures the page over window_s of wall time."""
    d.get(url)
    end = time.monotonic() + 400
    ready = ("window.formationView.replay !== null" if play else
             "window.formationView.frames > 2 && window.formationView.frame.t > 0")
    while time.monotonic() < end and not d.execute_script(f"return {ready}"):
        time.sleep(0.2)
    if play:
        d.execute_script("document.getElementById('play').click()")
    f0, t0 = d.execute_script("return window.formationView.frames"), time.monotonic()
    d.execute_script("window.formationView.renderMaxMs = 0")
    time.sleep(window_s)
    f1, t1 = d.execute_script("return window.formationView.frames"), time.monotonic()
    return {"frames_per_s": (f1 - f0) / (t1 - t0),
            "render_ms": d.execute_script("return window.formationView.renderMs"),
            "render_max_ms": d.execute_script("return window.formationView.renderMaxMs"),
            "ended_early": d.execute_script("return window.formationView.ended"),
            "frame_kib": len(d.execute_script("return JSON.stringify(window.formationView.frame)")) / 1024}


def with_browser(fn):
    tmp = tempfile.mkdtemp(prefix="formation-chromium-")
    d = tvb.browser(tmp)
    try:
        return fn(d)
    finally:
        d.quit()
        shutil.rmtree(tmp, ignore_errors=True)


def run_one(n, a, domain, work, with_view):
    out = work / f"n{n}-{a.mode}-{'view' if with_view else 'plain'}"
    cmd = bench_run.command_for(a.mode, n, a.seconds, a.dt, domain, out)
    cmd += ["--match-timeout", "400"]
    if with_view:
        cmd += ["--view", "--view-port", "0"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    result = {}
    try:
        if with_view:
            log = out / "logs" / "monitor.log"
            end = time.monotonic() + 60
            url = None
            while time.monotonic() < end and url is None and proc.poll() is None:
                try:
                    m = re.search(r"live view: (http://127\.0\.0\.1:\d+/)", log.read_text())
                    url = m.group(1) if m else None
                except OSError:
                    pass
                time.sleep(0.2)
            if url is None:
                raise RuntimeError(f"N = {n}: no live view line in {log}")
            result = with_browser(lambda d: measure_page(d, url, a.window))
        rc = proc.wait(timeout=1800)
        if rc != 0:
            raise RuntimeError(f"N = {n}: formation run exited {rc} ({out})")
        result["run"] = run_figure(out, a.mode)
    finally:
        if proc.poll() is None:
            bench_run.stop_group(proc, signal.SIGINT)
    return result


def replay_one(n, a, work):
    out = work / f"n{n}-sim"
    cmd = [str(bench_run.FORMATION), "sim", bench_run.SCENARIO, "--quiet", "--out", str(out),
           *bench_run.robot_overrides(n), "--set", "time.duration_s=60"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    view = subprocess.Popen([str(bench_run.FORMATION), "view", str(out), "--port", "0"],
                            stdout=subprocess.PIPE, text=True)
    try:
        line = view.stdout.readline()
        url = re.search(r"(http://127\.0\.0\.1:\d+/)", line).group(1)
        return with_browser(lambda d: measure_page(d, url, a.window, play=True))
    finally:
        view.terminate()
        view.wait(timeout=20)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robots", default="20,100")
    ap.add_argument("--mode", default="lockstep", choices=["lockstep", "realtime"])
    ap.add_argument("--dt", type=float, default=0.01, help="the runs' time.dt_s")
    ap.add_argument("--window", type=float, default=10.0, help="wall seconds measured")
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated seconds of each run")
    ap.add_argument("--replay", action="store_true", help="also measure a replay of each N")
    ap.add_argument("--keep", action="store_true", help="keep the run directories")
    a = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="formation-view-load-"))
    figure = "steps/s" if a.mode == "lockstep" else "deadline miss ratio"
    print(f"| N | what | frames/s at the page | render ms mean / max | frame KiB | {figure} with view | without |")
    print("|---|---|---|---|---|---|---|")
    domain = 130
    for n in [int(x) for x in a.robots.split(",")]:
        print(f"N = {n}: {a.mode} with the view ...", file=sys.stderr, flush=True)
        v = run_one(n, a, domain, work, True)
        print(f"N = {n}: {a.mode} without ...", file=sys.stderr, flush=True)
        p = run_one(n, a, domain + 1, work, False)
        domain += 2
        note = " (run ended inside the window)" if v.get("ended_early") else ""
        print(f"| {n} | {a.mode} run, dt {a.dt:g} s | {v['frames_per_s']:.1f}{note} | {v['render_ms']:.1f} / "
              f"{v['render_max_ms']:.1f} | {v['frame_kib']:.1f} | {v['run']:.4g} | {p['run']:.4g} |", flush=True)
        if a.replay:
            r = replay_one(n, a, work)
            print(f"| {n} | replay at 1x | {r['frames_per_s']:.1f} | {r['render_ms']:.1f} / {r['render_max_ms']:.1f} | "
                  f"{r['frame_kib']:.1f} | – | – |", flush=True)
    if not a.keep:
        shutil.rmtree(work, ignore_errors=True)
    else:
        print(f"run directories in {work}", file=sys.stderr)


if __name__ == "__main__":
    main()
