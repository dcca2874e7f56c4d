#!/usr/bin/python3
"""Runs the bare Fast DDS lockstep reference (build/bin/formation-bare, bench/bare_lockstep.cpp).

Spawns the 2N+2 processes of one run (leader, N plants, N agents, monitor) with a domain id
from the bench range 100-140, waits for them (bounded), and returns the monitor's JSON line:
robots, steps, steps_per_s, matched_s (launch -> every process ready), wall_s, plus what the
driver measured: cpu_s (user + sys of all the processes), resend_lines, abort_lines, exit codes.
Only its own children are ever signalled, by PID. Stdlib only; importable:

    from bare_lockstep import run_bare, BareFailed
    result = run_bare(robots=4, steps=3000, domain=117)

Command line: /usr/bin/python3 bench/bare_lockstep.py [--robots 4] [--steps 3000] [--repeats 1]
    [--transport shm|udp] [--delivery best-effort|reliable] [--batch K] [--domain D]
    [--timeout 120] [--json FILE]
prints one JSON line per run.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import resource
import shutil
import signal
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BARE = ROOT / "build" / "bin" / "formation-bare"
DOMAIN_RANGE = range(100, 141)  # the bench range, 100-140 inclusive
# From this N the runs discover through a discovery server (one truth: launcher/run.hpp).
SERVER_FROM_ROBOTS = int(re.search(r"kServerFromRobots = (\d+);",
                                   (ROOT / "launcher" / "run.hpp").read_text()).group(1))
ABORT_MARKS = ("Assertion", "terminate called", "Aborted")


class BareFailed(Exception):
    """A bare run that did not produce its result; str() is a report, reason a one-liner."""

    def __init__(self, report: str, reason: str, log_dir: Path | None = None):
        super().__init__(report)
        self.reason = reason
        self.log_dir = log_dir


def ensure_built() -> None:
    if BARE.is_file() and os.access(BARE, os.X_OK):
        return
    print(f"bare_lockstep: {BARE.relative_to(ROOT)} is missing; building it (-j2)", file=sys.stderr, flush=True)
    subprocess.run(["cmake", "--build", "build", "-j2", "--target", "formation-bare"], cwd=ROOT, check=True)
    if not BARE.is_file():
        raise SystemExit(f"bare_lockstep: {BARE} still missing after the build")


def _children_cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _shm_in_use() -> set[str]:
    used: set[str] = set()
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/maps", errors="replace") as f:
                for line in f:
                    i = line.find("/dev/shm/")
                    if i >= 0:
                        used.add(line[i:].rstrip("\n").removesuffix(" (deleted)"))
        except OSError:
            pass
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                try:
                    target = os.readlink(f"/proc/{pid}/fd/{fd}")
                except OSError:
                    continue
                if target.startswith("/dev/shm/"):
                    used.add(target)
        except OSError:
            pass
    return used


def clean_domain_shm(domain: int) -> int:
    """Removes the Fast DDS shared-memory port files of this domain's port range (7400 + 250 d
    ...) that no live process uses, as the launcher does after a run (a crashed process leaves
    them behind). The domain is this run's own. Returns the number removed."""
    base = 7400 + 250 * domain
    try:
        names = os.listdir("/dev/shm")
    except OSError:
        return 0
    used = _shm_in_use()
    removed = 0
    for name in names:
        for prefix in ("fastrtps_port", "sem.fastrtps_port"):
            if name.startswith(prefix):
                digits = ""
                for ch in name[len(prefix):]:
                    if not ch.isdigit():
                        break
                    digits += ch
                path = "/dev/shm/" + name
                if digits and base <= int(digits) < base + 250 and path not in used:
                    try:
                        os.remove(path)
                        removed += 1
                    except OSError:
                        pass
                break
    return removed


def _has_result(monitor_out: Path) -> bool:
    try:
        return monitor_out.stat().st_size > 0 and "}" in monitor_out.read_text()
    except OSError:
        return False


def _tail(path: Path, lines: int = 8) -> str:
    try:
        text = path.read_text(errors="replace").splitlines()
    except OSError as e:
        return f"    (cannot read {path}: {e})"
    return "\n".join("    " + line for line in text[-lines:]) if text else "    (empty)"


def _describe(code: int | None) -> str:
    if code is None:
        return "still running"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def run_bare(robots: int, steps: int = 3000, domain: int | None = None, transport: str = "shm",
             timeout_s: float = 120.0, process_timeout_s: float | None = None,
             keep_logs: bool = False, batch: int | None = None,
             delivery: str = "best-effort") -> dict:
    """One bare run. Returns the monitor's JSON fields plus cpu_s, command_wall_s, domain,
    resend_lines, abort_lines, teardown_failures (processes that failed after the monitor had
    printed its result, e.g. Fast DDS 2.9.1 aborting at teardown: the numbers stand; their logs
    are kept) and log_dir (None unless kept). Raises BareFailed when there is no result."""
    ensure_built()
    if process_timeout_s is None:
        process_timeout_s = max(60.0, 3.0 * robots)  # matching takes 20-30 s at N = 50
    if domain is None:
        domain = random.choice(DOMAIN_RANGE)
    if domain not in DOMAIN_RANGE:
        raise ValueError(f"domain {domain} is outside the bench range 100-140")
    log_dir = Path(tempfile.mkdtemp(prefix=f"formation-bare-n{robots}-d{domain}-"))
    common = ["--robots", str(robots), "--domain", str(domain), "--steps", str(steps),
              "--transport", transport, "--timeout", f"{process_timeout_s:g}",
              "--run-id", f"bare-{os.getpid()}-{domain}-{int(time.time())}"]
    if batch is not None:
        common += ["--batch", str(batch)]
    common += ["--delivery", delivery]
    roles = [("leader", None)] + [(r, i) for i in range(robots) for r in ("plant", "agent")] + [("monitor", None)]
    if robots >= SERVER_FROM_ROBOTS:  # the discovery server process first, as the launcher's
        roles.insert(0, ("server", None))
    cpu0 = _children_cpu_s()
    launch = time.monotonic()  # CLOCK_MONOTONIC, the clock the processes read
    procs: list[tuple[str, subprocess.Popen, Path]] = []
    monitor_out = log_dir / "monitor.stdout"
    try:
        for spawned, (role, i) in enumerate(roles):
            if spawned and spawned % 16 == 0:
                time.sleep(0.05)  # in groups of 16, 50 ms apart, as the launcher spawns
            name = role if i is None else f"{role}{i}"
            cmd = [str(BARE), "--role", role] + ([] if i is None else ["--id", str(i)]) + common
            if role == "monitor":
                cmd += ["--launch-time", f"{launch:.6f}"]
            err = log_dir / f"{name}.log"
            with open(err, "w") as ef, open(monitor_out if role == "monitor" else os.devnull, "w") as of:
                procs.append((name, subprocess.Popen(cmd, cwd=ROOT, stdout=of, stderr=ef,
                                                     stdin=subprocess.DEVNULL), err))
        deadline = launch + timeout_s
        failed: list[str] = []
        monitor_done_at = None
        while True:
            # The monitor prints its result before it reports done, and the others end only
            # after that: a process that fails once the result is out fails in its teardown.
            if monitor_done_at is None and _has_result(monitor_out):
                monitor_done_at = time.monotonic()
            codes = [p.poll() for n, p, _ in procs if n != "server"]
            early = [n for (n, p, _) in procs if p.poll() not in (None, 0) and monitor_done_at is None]
            if early and not _has_result(monitor_out):  # (re-read: it may have come meanwhile)
                failed = early
                break
            if early:
                monitor_done_at = time.monotonic()
            if all(c is not None for c in codes):
                break
            now = time.monotonic()
            # After the monitor's result the others end within a second; give them 15 s.
            if now > deadline or (monitor_done_at is not None and now - monitor_done_at > 15.0):
                failed = [n for (n, p, _) in procs if p.poll() is None and n != "server"]
                break
            time.sleep(0.02)
    finally:
        _stop(procs)
    wall = time.monotonic() - launch
    cpu_s = _children_cpu_s() - cpu0

    def count(marks) -> int:
        total = 0
        for _, _, err in procs:
            try:
                total += sum(1 for line in err.read_text(errors="replace").splitlines()
                             if any(m in line for m in marks))
            except OSError:
                pass
        return total

    result = None
    try:
        for line in monitor_out.read_text().splitlines():
            if line.startswith("{"):
                result = json.loads(line)
    except (OSError, ValueError):
        result = None
    bad = [n for n, p, _ in procs if p.returncode != 0]
    # Fast DDS leaves port files behind (always the discovery port's, more after a crash), as
    # the launcher knows: remove this run's, as it does.
    clean_domain_shm(domain)
    if result is None:
        lines = [f"bare_lockstep: N={robots} domain {domain} failed after {wall:.1f} s"]
        for n, p, err in procs:
            if p.returncode != 0 or n in failed:
                lines += [f"  {n}: {_describe(p.returncode)}; tail of {err}:", _tail(err)]
                if len(lines) > 4 * 6:
                    lines.append("  (more in the log directory)")
                    break
        lines.append(f"  logs kept in {log_dir}")
        blamed = (failed or bad or ["monitor"])[0]
        name, proc, err = next(t for t in procs if t[0] == blamed)
        text = [l for l in err.read_text(errors="replace").splitlines() if l.strip()] if err.is_file() else []
        reason = f"{name} {_describe(proc.returncode)}" + (f": {text[-1]}" if text else "")
        raise BareFailed("\n".join(lines), reason, log_dir)
    result.update(domain=domain, cpu_s=cpu_s, command_wall_s=wall, resend_lines=count(("re-sending",)),
                  abort_lines=count(ABORT_MARKS),
                  teardown_failures={n: _describe(p.returncode) for n, p, _ in procs if p.returncode != 0})
    if keep_logs or bad:
        result["log_dir"] = str(log_dir)
    else:
        result["log_dir"] = None
        shutil.rmtree(log_dir, ignore_errors=True)
    return result


def _stop(procs) -> None:
    """SIGTERM to our children still running, SIGKILL after 2 s; reaps all."""
    alive = [p for _, p, _ in procs if p.poll() is None]
    for p in alive:
        try:
            p.send_signal(signal.SIGTERM)
        except ProcessLookupError:
            pass
    t0 = time.monotonic()
    for p in alive:
        try:
            p.wait(timeout=max(0.1, 2.0 - (time.monotonic() - t0)))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, default=4)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--transport", choices=("shm", "udp"), default="shm")
    ap.add_argument("--domain", type=int, help="first domain id (100-140; default random), then the next ones")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds per run before it is stopped")
    ap.add_argument("--keep-logs", action="store_true")
    ap.add_argument("--batch", type=int, help="steps per leader and record batch (default: the "
                    "project's, process/lockstep.hpp kBatchSteps; 1: one sample per step)")
    ap.add_argument("--delivery", choices=("best-effort", "reliable"), default="best-effort",
                    help="lockstep data QoS, as formation run --delivery (default best-effort)")
    ap.add_argument("--json", metavar="FILE", help="also write the results as a JSON list")
    args = ap.parse_args()
    if args.robots < 1 or args.steps < 1 or args.repeats < 1:
        ap.error("--robots, --steps and --repeats must be positive")
    if args.domain is not None and args.domain not in DOMAIN_RANGE:
        ap.error("--domain must be in 100-140")
    first = args.domain if args.domain is not None else random.choice(DOMAIN_RANGE)
    results, failures = [], 0
    for rep in range(args.repeats):
        domain = DOMAIN_RANGE[(first - DOMAIN_RANGE.start + rep) % len(DOMAIN_RANGE)]
        try:
            r = run_bare(args.robots, args.steps, domain, args.transport, args.timeout, keep_logs=args.keep_logs,
                         batch=args.batch, delivery=args.delivery)
        except BareFailed as e:
            print(str(e), file=sys.stderr, flush=True)
            failures += 1
            continue
        results.append(r)
        print(json.dumps(r), flush=True)
    if len(results) > 1:
        print(f"bare_lockstep: N={args.robots}: median {statistics.median(r['steps_per_s'] for r in results):.0f} "
              f"steps/s over {len(results)} runs ({failures} failed)", file=sys.stderr)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
