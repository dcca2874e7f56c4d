#!/usr/bin/python3
"""Runs the same `formation run` many times back to back and writes one CSV row per run.

Each run is `build/bin/formation run configs/default.yaml --quiet --domain D --out DIR`
(N != 4: the N-robot scenario of bench_run.py, robot_overrides(); --transport if not shm), with
its own domain id from the bench range 100-140 in turn. Per run it records

  run, robots, exit_code, wall_s, steps_per_s, lockstep_resends, lockstep_resent_on_request,
  max_step_wall_s, steps_over_100ms, teardown_aborts, aborts, stderr_tail

exit_code: the launcher's ("timeout" if it was stopped after --timeout s); steps_per_s and the
three lockstep health keys from summary.json (an empty cell when absent); aborts: lines with
"Assertion", "terminate called" or "Aborted" in the run's logs/*.log; stderr_tail: the last
line of the launcher's stderr. At the end it prints the failures (exit != 0), the aborts, the
runs with re-sends, the runs with a step over 100 ms and the median steps/s.
Each run directory is removed after reading unless --keep; failed runs (exit != 0, or an abort)
are always kept, and named.

Usage: /usr/bin/python3 bench/repeat_runs.py --runs 100 [--robots 4] [--transport shm|udp]
           [--delivery best-effort|reliable]
           [--csv FILE] [--keep] [--timeout 300] [--work-dir DIR] [--first-domain D]
Without --csv the CSV goes to stdout (progress lines go to stderr).
"""

from __future__ import annotations

import argparse
import json
import random
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_run  # noqa: E402

COLUMNS = ["run", "robots", "exit_code", "wall_s", "steps_per_s", "lockstep_resends", "lockstep_resent_on_request",
           "max_step_wall_s", "steps_over_100ms", "teardown_aborts", "aborts", "stderr_tail"]
ABORT_MARKS = ("Assertion", "terminate called", "Aborted")


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def csv_cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def quoted(text: str) -> str:
    return '"' + text.replace('"', '""') + '"'


def count_aborts(run_dir: Path) -> int:
    n = 0
    for p in sorted((run_dir / "logs").glob("*.log")):
        try:
            n += sum(1 for line in p.read_text(errors="replace").splitlines()
                     if any(m in line for m in ABORT_MARKS))
        except OSError:
            pass
    return n


def command(robots: int, transport: str, domain: int, out: Path,
            delivery: str = "best-effort") -> list[str]:
    cmd = [str(bench_run.FORMATION), "run", bench_run.SCENARIO, "--quiet", "--domain", str(domain),
           "--out", str(out)]
    if transport != "shm":
        cmd += ["--transport", transport]
    cmd += ["--delivery", delivery]
    if robots != 4:
        cmd += bench_run.robot_overrides(robots)
    return cmd


def one_run(i: int, args, domain: int, work: Path) -> tuple[dict, Path | None]:
    """Returns the row and the run directory if it is kept."""
    out = work / f"run{i:04d}-d{domain}"
    r = bench_run.run_capture(command(args.robots, args.transport, domain, out, args.delivery), args.timeout)
    summary: dict = {}
    try:
        summary = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        pass
    tail = [l for l in r["stderr"].splitlines() if l.strip()]
    row = {"run": i, "robots": args.robots, "exit_code": "timeout" if r["code"] is None else r["code"],
           "wall_s": r["wall_s"], "steps_per_s": summary.get("steps_per_s"),
           "lockstep_resends": summary.get("lockstep_resends"),
           "lockstep_resent_on_request": summary.get("lockstep_resent_on_request"),
           "teardown_aborts": len(summary.get("teardown_aborts", [])) if summary else None,
           "max_step_wall_s": summary.get("max_step_wall_s"),
           "steps_over_100ms": summary.get("steps_over_100ms"), "aborts": count_aborts(out),
           "stderr_tail": tail[-1].strip() if tail else ""}
    failed = r["code"] != 0 or row["aborts"] > 0
    if failed or args.keep:
        return row, out
    shutil.rmtree(out, ignore_errors=True)
    return row, None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=100, help="number of runs (default 100)")
    ap.add_argument("--robots", type=int, default=4, help="robots (default 4: configs/default.yaml as is)")
    ap.add_argument("--transport", choices=("shm", "udp"), default="shm")
    ap.add_argument("--delivery", choices=("best-effort", "reliable"), default="best-effort",
                    help="lockstep data QoS (formation run --delivery; default best-effort)")
    ap.add_argument("--csv", metavar="FILE", help="write the CSV here (default: stdout)")
    ap.add_argument("--keep", action="store_true", help="keep every run directory (failed ones are always kept)")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds before a run is stopped (default 300)")
    ap.add_argument("--work-dir", metavar="DIR", help="where the run directories go (default: a new temporary one)")
    ap.add_argument("--first-domain", type=int, help="first domain id (100-140; default random), then in turn")
    args = ap.parse_args()
    if args.runs < 1 or args.robots < 1 or args.timeout <= 0:
        ap.error("--runs, --robots and --timeout must be positive")
    domains = list(bench_run.DOMAIN_RANGE)
    if args.first_domain is not None and args.first_domain not in domains:
        ap.error("--first-domain must be in 100-140")
    start = domains.index(args.first_domain) if args.first_domain is not None else random.randrange(len(domains))

    bench_run.ensure_built()
    if args.work_dir:
        base = Path(args.work_dir).resolve()
        base.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(prefix="repeat_runs-", dir=base))
    else:
        work = Path(tempfile.mkdtemp(prefix="formation-repeat_runs-"))
    sink = open(args.csv, "w") if args.csv else sys.stdout
    sink.write(",".join(COLUMNS) + "\n")
    sink.flush()
    log(f"repeat_runs: {args.runs} runs of N = {args.robots} over {args.transport}, domains from "
        f"{domains[start]} in turn; run directories in {work}")

    rows: list[dict] = []
    kept: list[Path] = []
    t_all = time.monotonic()
    try:
        for i in range(1, args.runs + 1):
            domain = domains[(start + i - 1) % len(domains)]
            row, run_dir = one_run(i, args, domain, work)
            rows.append(row)
            sink.write(",".join([csv_cell(row[c]) for c in COLUMNS[:-1]] + [quoted(row["stderr_tail"])]) + "\n")
            sink.flush()
            failed_kept = run_dir is not None and (row["exit_code"] != 0 or row["aborts"] > 0)
            if failed_kept:
                kept.append(run_dir)
            sps = row["steps_per_s"]
            log(f"[{i}/{args.runs}] domain {domain}: exit {row['exit_code']}, {row['wall_s']:.1f} s, "
                f"{'n/a' if sps is None else format(sps, '.0f')} steps/s, resends {csv_cell(row['lockstep_resends']) or 'n/a'}, "
                f"max step {csv_cell(row['max_step_wall_s']) or 'n/a'} s, over 100 ms "
                f"{csv_cell(row['steps_over_100ms']) or 'n/a'}, aborts {row['aborts']}"
                + (f"; kept {run_dir}" if failed_kept else "")
                + (f"; {row['stderr_tail']}" if row["exit_code"] != 0 else ""))
    except KeyboardInterrupt:
        log("repeat_runs: interrupted")
    finally:
        if sink is not sys.stdout:
            sink.close()

    failures = [r for r in rows if r["exit_code"] != 0]
    aborted = [r for r in rows if r["aborts"]]
    with_resends = [r for r in rows if (r["lockstep_resends"] or 0) > 0]
    slow = [r for r in rows if (r["steps_over_100ms"] or 0) > 0]
    speeds = [r["steps_per_s"] for r in rows if r["exit_code"] == 0 and r["steps_per_s"] is not None]
    have = lambda k: sum(1 for r in rows if r[k] is not None)  # noqa: E731
    log("")
    log(f"repeat_runs: {len(rows)} runs in {time.monotonic() - t_all:.0f} s (N = {args.robots}, {args.transport})")
    log(f"  failures (exit != 0): {len(failures)}" +
        (" (runs " + ", ".join(str(r["run"]) for r in failures) + ")" if failures else ""))
    log(f"  aborts: {sum(r['aborts'] for r in rows)} lines in {len(aborted)} runs")
    log(f"  runs with re-sends: {len(with_resends)}" +
        ("" if have("lockstep_resends") else " (summary.json has no lockstep_resends)"))
    log(f"  runs with a step over 100 ms: {len(slow)}" +
        ("" if have("steps_over_100ms") else " (summary.json has no steps_over_100ms)"))
    log(f"  median steps/s: {statistics.median(speeds):.0f}" if speeds else "  median steps/s: n/a")
    if kept:
        log("  failed runs kept: " + ", ".join(str(p) for p in kept))
    if args.keep:
        log(f"  all run directories kept in {work}")
    elif not kept:
        shutil.rmtree(work, ignore_errors=True)
    if args.csv:
        log(f"  CSV: {args.csv}")
    return 1 if failures or aborted else 0


if __name__ == "__main__":
    sys.exit(main())
