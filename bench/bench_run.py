#!/usr/bin/python3
"""Benchmark of the distributed system (`formation run`) for several robot counts.

For every N (default 4, 10, 20) it launches the 2N+2 processes over Fast DDS shared memory
twice: once in lockstep (~3000 steps as fast as possible) and once in realtime at 100 Hz
(20 s of wall clock), each --repeats times, and reads the run directory's summary.json:

  lockstep  steps_per_s, launch_to_matched_s, pss_kib_mean, pss_kib_max, final_formation_error
  realtime  deadline_miss_ratio, deadline_misses, latency_p50_s, latency_p99_s,
            launch_to_matched_s, pss_kib_mean, pss_kib_max

plus the wall time of the whole command. It prints a markdown table of the medians over the
repeats, the issue's targets marked met / missed, and optionally writes everything as JSON.

Scenario: configs/default.yaml with N robots on a circle of radius 2 m, a regular polygon
formation and a ring graph (the default square only exists for N = 4).

DDS domain ids are taken from 100-140, a distinct one per run, so a benchmark never shares a
domain with the test suite (150-160, 201-202).

Usage: /usr/bin/python3 bench/bench_run.py [--robots 4,10,20] [--repeats 1] [--steps 3000]
           [--realtime-seconds 20] [--json FILE] [--keep] [--keep-going]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FORMATION = ROOT / "build" / "bin" / "formation"
SCENARIO = "configs/default.yaml"
DOMAIN_RANGE = range(100, 141)  # 100-140 inclusive

LOCKSTEP_KEYS = ["steps_per_s", "launch_to_matched_s", "pss_kib_mean", "pss_kib_max",
                 "final_formation_error"]
REALTIME_KEYS = ["deadline_miss_ratio", "deadline_misses", "latency_p50_s", "latency_p99_s",
                 "launch_to_matched_s", "pss_kib_mean", "pss_kib_max"]

# Targets from the issue.
TARGET_LOCKSTEP = {4: 1000.0, 20: 250.0}   # steps/s, at least
TARGET_RT_N = 20
TARGET_MISS_RATIO = 0.005                  # below
TARGET_P99_S = 0.002                       # below
TARGET_MATCHED_N = 20
TARGET_MATCHED_S = 3.0                     # below


class RunFailed(Exception):
    def __init__(self, report: str, reason: str):
        super().__init__(report)
        self.reason = reason


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def tail(path: Path, lines: int = 25) -> str:
    try:
        text = path.read_text(errors="replace").splitlines()
    except OSError as e:
        return f"    (cannot read {path}: {e})"
    if not text:
        return "    (empty)"
    return "\n".join("    " + line for line in text[-lines:])


MAX_LOG_TAILS = 4


def clip(text: str, head: int = 8, tail_lines: int = 12) -> str:
    lines = text.strip().splitlines()
    if not lines:
        return "    (none)"
    if len(lines) > head + tail_lines + 1:
        lines = lines[:head] + [f"... ({len(lines) - head - tail_lines} lines left out)"] + lines[-tail_lines:]
    return "\n".join("    " + line for line in lines)


def parse_robots(text: str) -> list[int]:
    try:
        robots = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--robots wants comma-separated integers, got {text!r}")
    if not robots or any(n < 1 for n in robots):
        raise argparse.ArgumentTypeError(f"--robots wants positive integers, got {text!r}")
    return robots


def ensure_built() -> None:
    if FORMATION.is_file() and os.access(FORMATION, os.X_OK):
        return
    log(f"bench_run: {FORMATION.relative_to(ROOT)} is missing; running cmake --build build -j2")
    subprocess.run(["cmake", "--build", "build", "-j2"], cwd=ROOT, check=True)
    if not FORMATION.is_file():
        sys.exit(f"bench_run: {FORMATION} still missing after the build")


def command_for(mode: str, n: int, duration_s: float, dt_s: float, domain: int, out: Path) -> list[str]:
    cmd = [str(FORMATION), "run", SCENARIO, "--quiet", "--out", str(out), "--domain", str(domain),
           "--set", f"robots.count={n}",
           "--set", "robots.initial={layout: circle, radius_m: 2}",
           "--set", "formation.shape=polygon",
           "--set", "graph.topology=ring",
           "--set", f"time.dt_s={dt_s:g}",
           "--set", f"time.duration_s={duration_s:g}"]
    if mode == "realtime":
        cmd[4:4] = ["--mode", "realtime"]
    return cmd


def run_command(cmd: list[str], timeout_s: float) -> tuple[int | None, str, float]:
    """Runs cmd in its own process group; returns (exit code, stdout+stderr, wall seconds), the
    code None on a timeout and -signal if the launcher was killed by a signal.
    On timeout or interruption the whole group (the launcher and its children) is stopped."""
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)

    def stop_group(first: int) -> None:
        try:
            os.killpg(proc.pid, first)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait()

    try:
        out, _ = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        stop_group(signal.SIGTERM)
        out, _ = proc.communicate()
        wall = time.monotonic() - t0
        return None, (out or "") + f"\nbench_run: timed out after {timeout_s:g} s\n", wall
    except KeyboardInterrupt:
        stop_group(signal.SIGINT)
        raise
    wall = time.monotonic() - t0
    if proc.returncode != 0:
        # The launcher's children die with it (PR_SET_PDEATHSIG); make sure of it anyway.
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
    return proc.returncode, out or "", wall


def failing_logs(output: str, run_dir: Path) -> list[Path]:
    """The logs of the processes the launcher blamed ("... see <dir>/logs/<name>.log", and the
    indented "  <name> exited ..." lines), else none."""
    logs: list[Path] = []
    for line in output.splitlines():
        if "; see " in line:
            p = Path(line.rsplit("; see ", 1)[1].strip())
            if p.suffix == ".log" and p not in logs:
                logs.append(p)
        elif line.startswith("  ") and line.split():
            p = run_dir / "logs" / (line.split()[0] + ".log")
            if p.is_file() and p not in logs:
                logs.append(p)
    if not logs:
        # Nobody blamed (e.g. the launcher itself died): the logs that report a problem.
        marks = ("[error]", "[critical]", "Assertion", "terminate called", "Segmentation", "[warning]")
        for p in sorted((run_dir / "logs").glob("*.log")):
            if p.name == "launcher.log":
                continue
            try:
                text = p.read_text(errors="replace")
            except OSError:
                continue
            if any(m in text for m in marks):
                logs.append(p)
            if len(logs) >= 3:
                break
    return logs


def one_run(mode: str, n: int, args, domain: int, work: Path, label: str) -> dict:
    out = work / f"{mode}-n{n}-d{domain}"
    if mode == "lockstep":
        duration = args.steps * args.dt
        keys = LOCKSTEP_KEYS
    else:
        duration = args.realtime_seconds
        keys = REALTIME_KEYS
    cmd = command_for(mode, n, duration, args.dt, domain, out)
    code, output, wall = run_command(cmd, args.timeout)

    summary_path = out / "summary.json"
    summary = None
    problem = None
    if code is None:
        problem = f"timed out after {args.timeout:g} s"
    elif code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = "?"
        problem = f"the launcher was killed by signal {-code} ({name})"
    elif code != 0:
        problem = f"exit code {code}"
    elif not summary_path.is_file():
        problem = "no summary.json"
    else:
        try:
            summary = json.loads(summary_path.read_text())
        except ValueError as e:
            problem = f"summary.json does not parse: {e}"
        else:
            missing = [k for k in keys if not isinstance(summary.get(k), (int, float))]
            if missing:
                problem = f"summary.json lacks {', '.join(missing)}"
    if problem:
        shown = " ".join(a if a and " " not in a and "{" not in a else "'" + a + "'" for a in cmd)
        msg = [f"bench_run: {label} failed ({problem})",
               f"  command (in {ROOT}):", f"    {shown}",
               "  output:", clip(output),
               f"  tail of {out / 'logs' / 'launcher.log'}:",
               tail(out / "logs" / "launcher.log") if (out / "logs" / "launcher.log").is_file()
               else "    (not written: the launcher writes it while shutting down, so it died before that)"]
        blamed = failing_logs(output, out)
        for p in blamed[:MAX_LOG_TAILS]:
            msg += [f"  tail of {p}:", tail(p, 15)]
        if len(blamed) > MAX_LOG_TAILS:
            msg.append(f"  also failed (logs in {out / 'logs'}): "
                       + ", ".join(p.stem for p in blamed[MAX_LOG_TAILS:]))
        msg.append(f"  run directory kept: {out}")
        first = next((l.strip() for l in output.splitlines() if l.startswith("formation")), "")
        raise RunFailed("\n".join(msg), problem + (f": {first}" if first else ""))

    result = {k: float(summary[k]) for k in keys}
    result.update(mode=mode, robots=n, domain=domain, command_wall_s=wall,
                  steps=summary.get("steps"), halted_steps=summary.get("halted_steps"),
                  run_dir=str(out))
    if not args.keep:
        shutil.rmtree(out, ignore_errors=True)
    return result


def median_of(runs: list[dict], key: str) -> float | None:
    vals = [r[key] for r in runs if r.get(key) is not None]
    return statistics.median(vals) if vals else None


def fmt(v, spec: str) -> str:
    return "n/a" if v is None else format(v, spec)


def build_rows(robots: list[int], runs: list[dict], failures: list[dict]) -> list[dict]:
    rows = []
    for n in robots:
        ls = [r for r in runs if r["robots"] == n and r["mode"] == "lockstep"]
        rt = [r for r in runs if r["robots"] == n and r["mode"] == "realtime"]
        row = {"robots": n, "lockstep_runs": len(ls), "realtime_runs": len(rt),
               "lockstep_failed": sum(1 for f in failures if f["robots"] == n and f["mode"] == "lockstep"),
               "realtime_failed": sum(1 for f in failures if f["robots"] == n and f["mode"] == "realtime")}
        for k in LOCKSTEP_KEYS + ["command_wall_s"]:
            row["lockstep_" + k] = median_of(ls, k)
        for k in REALTIME_KEYS + ["command_wall_s"]:
            row["realtime_" + k] = median_of(rt, k)
        # Matching time and memory: the worse of the two modes.
        for k in ("launch_to_matched_s", "pss_kib_mean", "pss_kib_max"):
            vals = [v for v in (row["lockstep_" + k], row["realtime_" + k]) if v is not None]
            row[k] = max(vals) if vals else None
        if len(ls) > 1:
            vals = [r["steps_per_s"] for r in ls]
            row["lockstep_steps_per_s_min"] = min(vals)
            row["lockstep_steps_per_s_max"] = max(vals)
        rows.append(row)
    return rows


def markdown_table(rows: list[dict]) -> str:
    head = ["N", "lockstep steps/s", "realtime miss ratio %", "latency p50 ms", "latency p99 ms",
            "matched s", "PSS mean / max MiB per process"]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---:" for _ in head) + "|"]
    for r in rows:
        def cell(mode: str, v, spec: str, scale: float = 1.0) -> str:
            if v is None and r[mode + "_failed"]:
                return "FAILED"
            text = fmt(None if v is None else scale * v, spec)
            return text + (f" ({r[mode + '_failed']} failed)" if r[mode + "_failed"] else "")

        miss = r["realtime_deadline_miss_ratio"]
        p50 = r["realtime_latency_p50_s"]
        p99 = r["realtime_latency_p99_s"]
        pm, px = r["pss_kib_mean"], r["pss_kib_max"]
        cells = [str(r["robots"]),
                 cell("lockstep", r["lockstep_steps_per_s"], ".0f"),
                 cell("realtime", miss, ".3f", 100),
                 cell("realtime", p50, ".3f", 1e3),
                 cell("realtime", p99, ".3f", 1e3),
                 fmt(r["launch_to_matched_s"], ".2f"),
                 f"{fmt(None if pm is None else pm / 1024, '.1f')} / {fmt(None if px is None else px / 1024, '.1f')}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def evaluate_targets(rows: list[dict]) -> list[dict]:
    by_n = {r["robots"]: r for r in rows}
    targets = []

    def add(name: str, n: int, value, ok, shown: str) -> None:
        row = by_n.get(n)
        if row is None:
            status = "not measured"
        elif value is None:
            status = "not measured (run failed)" if row["lockstep_failed"] or row["realtime_failed"] else "not measured"
        else:
            status = "met" if ok(value) else "missed"
        targets.append({"target": name, "robots": n, "value": value, "status": status,
                        "shown": shown if value is not None else "n/a"})

    for n, lo in TARGET_LOCKSTEP.items():
        v = by_n.get(n, {}).get("lockstep_steps_per_s")
        add(f"lockstep >= {lo:.0f} steps/s at N = {n}", n, v, lambda x, lo=lo: x >= lo,
            fmt(v, ".0f") + " steps/s")
    r = by_n.get(TARGET_RT_N, {})
    v = r.get("realtime_deadline_miss_ratio")
    add(f"realtime 100 Hz, N = {TARGET_RT_N}: deadline misses < {100 * TARGET_MISS_RATIO:g} %",
        TARGET_RT_N, v, lambda x: x < TARGET_MISS_RATIO, fmt(None if v is None else 100 * v, ".3f") + " %")
    v = r.get("realtime_latency_p99_s")
    add(f"realtime 100 Hz, N = {TARGET_RT_N}: latency p99 < {1e3 * TARGET_P99_S:g} ms",
        TARGET_RT_N, v, lambda x: x < TARGET_P99_S, fmt(None if v is None else 1e3 * v, ".3f") + " ms")
    v = by_n.get(TARGET_MATCHED_N, {}).get("launch_to_matched_s")
    add(f"N = {TARGET_MATCHED_N} matched within {TARGET_MATCHED_S:g} s of launch",
        TARGET_MATCHED_N, v, lambda x: x < TARGET_MATCHED_S, fmt(v, ".2f") + " s")
    return targets


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", type=parse_robots, default=[4, 10, 20],
                    help="comma-separated robot counts (default 4,10,20)")
    ap.add_argument("--repeats", type=int, default=1, help="runs per configuration; the median is reported")
    ap.add_argument("--steps", type=int, default=3000, help="lockstep steps per run (default 3000)")
    ap.add_argument("--dt", type=float, default=0.01, help="time step in s (default 0.01, i.e. 100 Hz)")
    ap.add_argument("--realtime-seconds", type=float, default=20.0,
                    help="realtime run duration in s (default 20)")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds before a run is killed (default 300)")
    ap.add_argument("--json", metavar="FILE", help="also write the results as JSON to FILE")
    ap.add_argument("--keep", action="store_true", help="keep the run directories (printed at the end)")
    ap.add_argument("--keep-going", action="store_true",
                    help="after a failed run, report it and go on with the others (exit status 1 at the end); "
                         "by default the first failure ends the benchmark")
    ap.add_argument("--work-dir", metavar="DIR",
                    help="where to create the run directories (default: a new temporary directory)")
    args = ap.parse_args()
    if args.repeats < 1 or args.steps < 1 or args.dt <= 0 or args.realtime_seconds <= 0:
        ap.error("--repeats, --steps, --dt and --realtime-seconds must be positive")

    ensure_built()
    if args.work_dir:
        work = Path(args.work_dir).resolve()
        work.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(prefix="bench_run-", dir=work))
    else:
        work = Path(tempfile.mkdtemp(prefix="formation-bench_run-"))

    plan = [(mode, n, rep) for n in args.robots for rep in range(args.repeats)
            for mode in ("lockstep", "realtime")]
    # A distinct domain per run, from a random starting point in 100-140 (wrapping only if a
    # benchmark has more runs than there are ids).
    domains = list(DOMAIN_RANGE)
    start = random.randrange(len(domains))
    domains = domains[start:] + domains[:start]
    if len(plan) > len(domains):
        log(f"bench_run: {len(plan)} runs but only {len(domains)} domain ids in 100-140; ids will repeat")

    log(f"bench_run: {len(plan)} runs, N = {','.join(map(str, args.robots))}, repeats {args.repeats}, "
        f"lockstep {args.steps} steps, realtime {args.realtime_seconds:g} s at {1 / args.dt:g} Hz; "
        f"run directories in {work}")
    runs: list[dict] = []
    failures: list[dict] = []
    t_all = time.monotonic()
    try:
        for i, (mode, n, rep) in enumerate(plan):
            domain = domains[i % len(domains)]
            label = f"[{i + 1}/{len(plan)}] {mode} N={n} rep {rep + 1}/{args.repeats} domain {domain}"
            try:
                r = one_run(mode, n, args, domain, work, label)
            except RunFailed as e:
                if not args.keep_going:
                    raise
                log(str(e))
                failures.append({"mode": mode, "robots": n, "repeat": rep + 1, "domain": domain,
                                 "reason": e.reason, "report": str(e)})
                continue
            runs.append(r)
            if mode == "lockstep":
                detail = (f"{r['steps_per_s']:.0f} steps/s, final formation error "
                          f"{r['final_formation_error']:.3g} m")
            else:
                detail = (f"misses {r['deadline_misses']:.0f} ({100 * r['deadline_miss_ratio']:.3f} %), "
                          f"latency p50 {1e3 * r['latency_p50_s']:.3f} ms p99 {1e3 * r['latency_p99_s']:.3f} ms")
            log(f"{label}: {detail}, matched {r['launch_to_matched_s']:.2f} s, "
                f"PSS mean {r['pss_kib_mean'] / 1024:.1f} MiB max {r['pss_kib_max'] / 1024:.1f} MiB, "
                f"wall {r['command_wall_s']:.1f} s")
    except RunFailed as e:
        log(str(e))
        log(f"bench_run: stopped at the first failure (--keep-going runs the rest); "
            f"run directories in {work}")
        return 1
    except KeyboardInterrupt:
        log(f"bench_run: interrupted; run directories left in {work}")
        return 130

    rows = build_rows(args.robots, runs, failures)
    targets = evaluate_targets(rows)
    print(f"Formation distributed benchmark (shm, {args.repeats} repeat(s), median; lockstep "
          f"{args.steps} steps, realtime {args.realtime_seconds:g} s at {1 / args.dt:g} Hz)")
    print()
    print(markdown_table(rows))
    print()
    print("matched s and PSS: the worse of the lockstep and realtime runs.")
    if failures:
        print()
        print("Failed runs: " + "; ".join(
            f"{f['mode']} N={f['robots']} rep {f['repeat']} (domain {f['domain']}): {f['reason']}"
            for f in failures))
    print()
    print("Targets:")
    for t in targets:
        print(f"- {t['target']}: {t['shown']} -> {t['status']}")
    if args.json:
        doc = {"scenario": SCENARIO, "robots": args.robots, "repeats": args.repeats, "steps": args.steps,
               "dt_s": args.dt, "realtime_seconds": args.realtime_seconds,
               "total_wall_s": time.monotonic() - t_all,
               "rows": rows, "targets": targets, "runs": runs, "failures": failures}
        Path(args.json).write_text(json.dumps(doc, indent=2) + "\n")
        log(f"bench_run: wrote {args.json}")
    if args.keep or failures:
        log(f"bench_run: run directories kept in {work}" + ("" if args.keep else " (failed runs only)"))
    else:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
