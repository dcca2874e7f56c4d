#!/usr/bin/python3
"""Benchmark of the distributed system (`formation run`) for several robot counts.

For every N (default 4, 10, 20; also 50, 100) it launches the 2N+2 processes over Fast DDS
shared memory three times: once in lockstep (~3000 steps as fast as possible), right after it
the bare Fast DDS reference of the same lockstep pattern (build/bin/formation-bare, see
bench/bare_lockstep.cpp: the same processes, topics, types and QoS with trivial maths), and
once in realtime (20 s of wall clock at 100 Hz, at 20 Hz from N = 50), each --repeats times.
From the run directory's summary.json:

  lockstep  steps_per_s, launch_to_matched_s, pss_kib_mean, pss_kib_max, final_formation_error
  bare      steps_per_s (its monitor's), and ratio = lockstep steps/s / bare steps/s (the
            median of the per-repeat ratios: each pair ran back to back under the same load)
  realtime  deadline_miss_ratio, deadline_misses, latency_p50_s, latency_p99_s,
            launch_to_matched_s, pss_kib_mean, pss_kib_max

plus the wall time of the whole command. It prints a markdown table of the medians over the
repeats, the issue's targets marked met / missed, and optionally writes everything as JSON.

Scenario: configs/default.yaml with N robots on a circle of radius 2 m, a regular polygon
formation and a ring graph (the default square only exists for N = 4); robot_overrides(n) and
command_for() build it, and bench/repeat_runs.py and bench/cost_curve.py import them.

DDS domain ids are taken from 100-140, a distinct one per run, so a benchmark never shares a
domain with the test suite (150-160, 201-202).

Usage: /usr/bin/python3 bench/bench_run.py [--robots 4,10,20,50,100] [--repeats 1] [--steps 3000]
           [--realtime-seconds 20] [--json FILE] [--keep] [--keep-going] [--no-bare]
           [--delivery best-effort|reliable]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import resource
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bare_lockstep  # noqa: E402  (bench/bare_lockstep.py, next to this file)

ROOT = Path(__file__).resolve().parent.parent
FORMATION = ROOT / "build" / "bin" / "formation"
SCENARIO = "configs/default.yaml"
DOMAIN_RANGE = range(100, 141)  # 100-140 inclusive

LOCKSTEP_KEYS = ["steps_per_s", "launch_to_matched_s", "pss_kib_mean", "pss_kib_max",
                 "final_formation_error"]
REALTIME_KEYS = ["deadline_miss_ratio", "deadline_misses", "latency_p50_s", "latency_p99_s",
                 "launch_to_matched_s", "pss_kib_mean", "pss_kib_max"]

# Targets from issue 9.
TARGET_RATIO = {4: 0.8, 20: 0.8}                     # lockstep / bare steps/s, at least
TARGET_LOCKSTEP = {4: 2000.0, 20: 300.0, 50: 100.0}  # lockstep steps/s, at least
TARGET_RT_N = 20                                     # realtime at 100 Hz, N = 20:
TARGET_MISS_RATIO = 0.005                            #   deadline-miss ratio below
TARGET_P99_S = 0.005                                 #   latency p99 below (s)
TARGET_PSS_KIB = 10240.0                             # PSS per process, at most (every N)

# From N = 50 the realtime runs are at 20 Hz (--set time.dt_s=0.05): 100 Hz is out of reach.
SLOW_REALTIME_FROM_N = 50
SLOW_REALTIME_DT_S = 0.05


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


def robot_overrides(n: int) -> list[str]:
    """--set arguments turning configs/default.yaml into the N-robot benchmark scenario: N robots
    on a circle of radius 2 m, a regular polygon formation, a ring graph."""
    return ["--set", f"robots.count={n}",
            "--set", "robots.initial={layout: circle, radius_m: 2}",
            "--set", "formation.shape=polygon",
            "--set", "graph.topology=ring"]


def realtime_dt_s(n: int, dt_s: float) -> float:
    """The realtime step at N robots: dt_s, but 20 Hz from N = SLOW_REALTIME_FROM_N."""
    return max(dt_s, SLOW_REALTIME_DT_S) if n >= SLOW_REALTIME_FROM_N else dt_s


def command_for(mode: str, n: int, duration_s: float, dt_s: float, domain: int, out: Path,
                transport: str = "shm", delivery: str = "best-effort") -> list[str]:
    cmd = [str(FORMATION), "run", SCENARIO, "--quiet", "--out", str(out), "--domain", str(domain),
           *robot_overrides(n),
           "--set", f"time.dt_s={dt_s:g}",
           "--set", f"time.duration_s={duration_s:g}"]
    if mode == "realtime":
        cmd[4:4] = ["--mode", "realtime"]
    if transport != "shm":
        cmd[4:4] = ["--transport", transport]
    if mode == "lockstep":
        cmd[4:4] = ["--delivery", delivery]
    return cmd


def stop_group(proc: subprocess.Popen, first: int) -> None:
    """Signals the process group of proc (a child started with start_new_session: the launcher
    and its children, nothing else), then SIGKILL after 5 s; reaps proc."""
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


def run_command(cmd: list[str], timeout_s: float) -> tuple[int | None, str, float]:
    """Runs cmd in its own process group; returns (exit code, stdout+stderr, wall seconds), the
    code None on a timeout and -signal if the launcher was killed by a signal.
    On timeout or interruption the whole group (the launcher and its children) is stopped."""
    r = run_capture(cmd, timeout_s, merge_output=True)
    out = r["stdout"]
    if r["code"] is None:
        out += f"\nbench_run: timed out after {timeout_s:g} s\n"
    return r["code"], out, r["wall_s"]


def children_cpu_s() -> float:
    """User + system CPU seconds of every reaped descendant of this process so far."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def run_capture(cmd: list[str], timeout_s: float, merge_output: bool = False) -> dict:
    """Runs cmd (from ROOT) in its own process group and returns {code, stdout, stderr, wall_s,
    cpu_s}: code None on a timeout (the group is then stopped), -signal if cmd was killed;
    cpu_s is the user + sys time of cmd and of every process it reaped (a `formation run`
    reaps all its children), from RUSAGE_CHILDREN around it. merge_output: stderr into stdout."""
    cpu0 = children_cpu_s()
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT if merge_output else subprocess.PIPE,
                            stdin=subprocess.DEVNULL, text=True, start_new_session=True)
    code: int | None
    try:
        out, err = proc.communicate(timeout=timeout_s)
        code = proc.returncode
    except subprocess.TimeoutExpired:
        stop_group(proc, signal.SIGTERM)
        out, err = proc.communicate()
        code = None
    except KeyboardInterrupt:
        stop_group(proc, signal.SIGINT)
        raise
    wall = time.monotonic() - t0
    if code is not None and code != 0:
        # The launcher's children die with it (PR_SET_PDEATHSIG); make sure of it anyway.
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
    return {"code": code, "stdout": out or "", "stderr": err or "", "wall_s": wall,
            "cpu_s": children_cpu_s() - cpu0}


def error_line(output: str) -> str:
    """The launcher's own error line ("formation run: ..."), else the last non-empty line."""
    lines = [l.strip() for l in output.splitlines() if l.strip()]
    return next((l for l in lines if l.startswith("formation")), lines[-1] if lines else "")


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


def bare_run(n: int, args, domain: int, label: str) -> dict:
    """The bare reference at N robots, as a result like one_run's (mode "bare")."""
    try:
        r = bare_lockstep.run_bare(n, args.steps, domain, timeout_s=args.timeout,
                                   delivery=args.delivery)
    except bare_lockstep.BareFailed as e:
        raise RunFailed(f"bench_run: {label} failed\n{e}", e.reason) from None
    if r["teardown_failures"]:
        log(f"bench_run: {label}: after the result, {r['teardown_failures']} (logs in {r['log_dir']})")
    return {"mode": "bare", "robots": n, "domain": domain, "steps_per_s": float(r["steps_per_s"]),
            "bare_matched_s": r["matched_s"], "cpu_s": r["cpu_s"], "command_wall_s": r["command_wall_s"],
            "resend_lines": r["resend_lines"], "steps": r["steps"]}


def one_run(mode: str, n: int, args, domain: int, work: Path, label: str) -> dict:
    out = work / f"{mode}-n{n}-d{domain}"
    if mode == "lockstep":
        duration = args.steps * args.dt
        dt = args.dt
        keys = LOCKSTEP_KEYS
    else:
        duration = args.realtime_seconds
        dt = realtime_dt_s(n, args.dt)
        keys = REALTIME_KEYS
    cmd = command_for(mode, n, duration, dt, domain, out, delivery=args.delivery)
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
    result.update(mode=mode, robots=n, domain=domain, command_wall_s=wall, dt_s=dt,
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
        bare = [r for r in runs if r["robots"] == n and r["mode"] == "bare"]
        rt = [r for r in runs if r["robots"] == n and r["mode"] == "realtime"]
        row = {"robots": n, "lockstep_runs": len(ls), "bare_runs": len(bare), "realtime_runs": len(rt),
               "lockstep_failed": sum(1 for f in failures if f["robots"] == n and f["mode"] == "lockstep"),
               "bare_failed": sum(1 for f in failures if f["robots"] == n and f["mode"] == "bare"),
               "realtime_failed": sum(1 for f in failures if f["robots"] == n and f["mode"] == "realtime"),
               "realtime_hz": 1.0 / rt[0]["dt_s"] if rt else None}
        for k in LOCKSTEP_KEYS + ["command_wall_s"]:
            row["lockstep_" + k] = median_of(ls, k)
        row["bare_steps_per_s"] = median_of(bare, "steps_per_s")
        # The ratio of each lockstep run to the bare run right after it (same repeat, same load).
        pairs = [(l["steps_per_s"], b["steps_per_s"]) for l in ls for b in bare
                 if l["repeat"] == b["repeat"] and b["steps_per_s"] > 0]
        row["ratio"] = statistics.median(a / b for a, b in pairs) if pairs else None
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
    head = ["N", "lockstep steps/s", "bare steps/s", "ratio", "realtime Hz", "realtime miss ratio %",
            "latency p50 ms", "latency p99 ms", "matched s", "PSS mean / max MiB per process"]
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
                 cell("bare", r["bare_steps_per_s"], ".0f"),
                 fmt(r["ratio"], ".2f"),
                 fmt(r["realtime_hz"], ".0f"),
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

    for n, lo in TARGET_RATIO.items():
        v = by_n.get(n, {}).get("ratio")
        add(f"lockstep / bare >= {lo:g} at N = {n}", n, v, lambda x, lo=lo: x >= lo, fmt(v, ".2f"))
    for n, lo in TARGET_LOCKSTEP.items():
        v = by_n.get(n, {}).get("lockstep_steps_per_s")
        add(f"lockstep >= {lo:.0f} steps/s at N = {n}", n, v, lambda x, lo=lo: x >= lo,
            fmt(v, ".0f") + " steps/s")
    r = by_n.get(TARGET_RT_N, {})
    v = r.get("realtime_deadline_miss_ratio")
    add(f"realtime 100 Hz, N = {TARGET_RT_N}: deadline-miss ratio < {TARGET_MISS_RATIO:g}",
        TARGET_RT_N, v, lambda x: x < TARGET_MISS_RATIO, fmt(v, ".4f"))
    v = r.get("realtime_latency_p99_s")
    add(f"realtime 100 Hz, N = {TARGET_RT_N}: latency p99 < {1e3 * TARGET_P99_S:g} ms",
        TARGET_RT_N, v, lambda x: x < TARGET_P99_S, fmt(None if v is None else 1e3 * v, ".3f") + " ms")
    for n in sorted(by_n):
        v = by_n[n].get("pss_kib_max")
        add(f"PSS <= {TARGET_PSS_KIB:.0f} KiB per process at N = {n}", n, v, lambda x: x <= TARGET_PSS_KIB,
            fmt(v, ".0f") + " KiB (max)")
    return targets


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", type=parse_robots, default=[4, 10, 20],
                    help="comma-separated robot counts (default 4,10,20; e.g. 4,10,20,50,100: realtime "
                         f"at {1 / SLOW_REALTIME_DT_S:g} Hz from N = {SLOW_REALTIME_FROM_N})")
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
    ap.add_argument("--no-bare", action="store_true", help="skip the bare reference (no ratio)")
    ap.add_argument("--delivery", choices=("best-effort", "reliable"), default="best-effort",
                    help="lockstep data QoS of the runs and the bare reference (default best-effort)")
    ap.add_argument("--work-dir", metavar="DIR",
                    help="where to create the run directories (default: a new temporary directory)")
    args = ap.parse_args()
    if args.repeats < 1 or args.steps < 1 or args.dt <= 0 or args.realtime_seconds <= 0:
        ap.error("--repeats, --steps, --dt and --realtime-seconds must be positive")

    ensure_built()
    if not args.no_bare:
        bare_lockstep.ensure_built()
    if args.work_dir:
        work = Path(args.work_dir).resolve()
        work.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(prefix="bench_run-", dir=work))
    else:
        work = Path(tempfile.mkdtemp(prefix="formation-bench_run-"))

    modes = ("lockstep", "realtime") if args.no_bare else ("lockstep", "bare", "realtime")
    plan = [(mode, n, rep) for n in args.robots for rep in range(args.repeats) for mode in modes]
    # A distinct domain per run, from a random starting point in 100-140 (wrapping only if a
    # benchmark has more runs than there are ids).
    domains = list(DOMAIN_RANGE)
    start = random.randrange(len(domains))
    domains = domains[start:] + domains[:start]
    if len(plan) > len(domains):
        log(f"bench_run: {len(plan)} runs but only {len(domains)} domain ids in 100-140; ids will repeat")

    log(f"bench_run: {len(plan)} runs, N = {','.join(map(str, args.robots))}, repeats {args.repeats}, "
        f"lockstep {args.steps} steps{'' if args.no_bare else ' and the bare reference'}, realtime "
        f"{args.realtime_seconds:g} s at {1 / args.dt:g} Hz ({1 / realtime_dt_s(10**6, args.dt):g} Hz from "
        f"N = {SLOW_REALTIME_FROM_N}); "
        f"run directories in {work}")
    runs: list[dict] = []
    failures: list[dict] = []
    t_all = time.monotonic()
    try:
        for i, (mode, n, rep) in enumerate(plan):
            domain = domains[i % len(domains)]
            label = f"[{i + 1}/{len(plan)}] {mode} N={n} rep {rep + 1}/{args.repeats} domain {domain}"
            try:
                r = bare_run(n, args, domain, label) if mode == "bare" else one_run(mode, n, args, domain, work, label)
            except RunFailed as e:
                if not args.keep_going:
                    raise
                log(str(e))
                failures.append({"mode": mode, "robots": n, "repeat": rep + 1, "domain": domain,
                                 "reason": e.reason, "report": str(e)})
                continue
            r["repeat"] = rep + 1
            runs.append(r)
            if mode == "bare":
                ls = next((x for x in reversed(runs) if x["mode"] == "lockstep" and x["robots"] == n
                           and x["repeat"] == rep + 1), None)
                ratio = f", ratio {ls['steps_per_s'] / r['steps_per_s']:.2f}" if ls and r["steps_per_s"] > 0 else ""
                log(f"{label}: bare reference {r['steps_per_s']:.0f} steps/s{ratio}, "
                    f"matched {r['bare_matched_s']:.2f} s, cpu {r['cpu_s']:.1f} s, wall {r['command_wall_s']:.1f} s")
                continue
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
    print(f"Formation distributed benchmark (shm, {args.repeats} repeat(s), median; lockstep and bare "
          f"{args.steps} steps, realtime {args.realtime_seconds:g} s at the rate shown)")
    print()
    print(markdown_table(rows))
    print()
    print("matched s and PSS: the worse of the lockstep and realtime runs. bare: formation-bare, the same "
          "lockstep pattern over Fast DDS with trivial maths; ratio = lockstep / bare, run back to back.")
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
