#!/usr/bin/env python3
"""The live view end to end, in headless Chromium (Debian's chromium and chromium-driver,
driven by python3-selenium): a realtime `formation run --view` of the default scenario, the page
showing the robots move and the error plot grow, a loss set on link 1->2, a restart of agent3
and a kill of plant3 with the page's controls (checked on the page and in faults.csv, links.csv
and summary.json), then
`formation view RUN_DIR` replaying the run (slider checked against states.csv, play at 10x),
and the refusal of a non-loopback address. Screenshots go to WORK/screenshots.

    test_view_browser.py FORMATION_BIN SOURCE_DIR WORK_DIR DOMAIN
    test_view_browser.py --docs-shot FORMATION_BIN SOURCE_DIR WORK_DIR DOMAIN OUT.png
        (the screenshot of docs/view.md: configs/ring20.yaml in realtime, link 3 -> 4 down)

Every wait is bounded; nothing reaches beyond 127.0.0.1 (Chromium's resolver maps every other
host to nothing, and its background networking is off).
"""
import csv
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select

DURATION_S = 14.0
DT_S = 0.01


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def wait_for(what, pred, timeout_s, every_s=0.1):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        v = pred()
        if v:
            return v
        time.sleep(every_s)
    fail(f"{what}: not within {timeout_s:.0f} s")


def browser(tmp, size="1400,900"):
    o = webdriver.ChromeOptions()
    o.binary_location = "/usr/bin/chromium"
    for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
              "--no-first-run", "--disable-background-networking", "--disable-component-update",
              "--disable-sync", "--disable-default-apps", "--disable-domain-reliability",
              "--no-pings", "--host-resolver-rules=MAP * ~NOTFOUND , EXCLUDE 127.0.0.1",
              f"--window-size={size}", f"--user-data-dir={tmp}"]:
        o.add_argument(a)
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)


def js(d, expr):
    return d.execute_script(f"return {expr};")


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def check_refusals(formation, run_dir):
    """A non-loopback address is refused unless asked for, by both commands."""
    for args in ([formation, "view", run_dir, "--address", "0.0.0.0"],
                 [formation, "run", "--view", "--view-address", "10.1.2.3", run_dir + "/scenario.yaml"]):
        p = subprocess.run(args, capture_output=True, text=True, timeout=60)
        if p.returncode != 2 or "allow-remote" not in p.stderr:
            fail(f"{' '.join(args[1:3])} with a non-loopback address: exit {p.returncode}, {p.stderr!r}")
    print("non-loopback addresses refused (exit 2) by formation view and formation run --view")
    empty = tempfile.mkdtemp(prefix="formation-not-a-run-")
    p = subprocess.run([formation, "view", empty, "--port", "0"], capture_output=True, text=True, timeout=60)
    os.rmdir(empty)
    if p.returncode != 2 or "no run directory" not in p.stderr:
        fail(f"formation view of an empty directory: exit {p.returncode}, {p.stderr!r}")
    print("formation view refuses a directory that is no run directory (exit 2)")


def live(formation, work, domain, d, shots):
    run_dir = os.path.join(work, "live")
    log = open(os.path.join(work, "run.out"), "w")
    run, page = start_live(formation, os.path.join(SOURCE_DIR, "configs", "default.yaml"), run_dir,
                           domain, log, ["--set", f"time.duration_s={DURATION_S}"])
    try:
        d.get(page)
        wait_for("frames of a started run", lambda: js(d, "window.formationView.frame && window.formationView.frame.t > 0.3"), 90)
        run_info = js(d, "window.formationView.run")
        if run_info["robots"] != 4 or run_info["source"] != "live":
            fail(f"run description: {run_info}")
        edges = [tuple(e) for e in run_info["edges"]]
        t0 = js(d, "window.formationView.frame.t")
        p0 = js(d, "window.formationView.frame.p")
        plotted0 = js(d, "window.formationView.plotted")
        plot0 = js(d, "document.getElementById('plot').toDataURL()")
        wait_for("one simulated second more", lambda: js(d, f"window.formationView.frame.t >= {t0 + 1.0}"), 30)
        p1 = js(d, "window.formationView.frame.p")
        plotted1 = js(d, "window.formationView.plotted")
        moved = max(((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) ** 0.5 for a, b in zip(p0, p1))
        if moved < 0.05:
            fail(f"the robots moved {moved:.4f} m in a simulated second")
        # metric rows every step (output_every 1): about 100 more per simulated second
        if plotted1 - plotted0 < 80 or js(d, "document.getElementById('plot').toDataURL()") == plot0:
            fail(f"the error plot did not grow: {plotted0} -> {plotted1} rows")
        print(f"live: robots moved up to {moved:.3f} m in 1 s; the plot went {plotted0} -> {plotted1} rows")

        # A loss of 1 on link 1 -> 2, with the page's controls.
        Select(d.find_element(By.ID, "f-link")).select_by_value("1-2")
        d.find_element(By.ID, "f-loss").send_keys("1")
        t_apply = js(d, "window.formationView.frame.t")
        d.find_element(By.ID, "f-apply").click()
        wait_for("the fault's answer", lambda: d.find_element(By.ID, "f-result").text.startswith("sent:"), 20)
        e12 = edges.index((1, 2))
        # The receiving agent reports its links every second: the edge goes to 0 % within two.
        wait_for("link 1 -> 2 at 0 % on the page",
                 lambda: js(d, f"window.formationView.frame.links[{e12}][0] === 0"), 20)
        # (read in one go: the page rebuilds the table at every frame)
        rows = js(d, "Array.from(document.querySelectorAll('#links tbody tr')).map((r) => r.innerText)")
        cell = [r for r in rows if r.startswith("1 → 2")]
        if not cell or "0 %" not in cell[0]:
            fail(f"the links table does not show 1 -> 2 at 0 %: {cell}")
        d.execute_script("window.scrollTo(0, 0)")
        d.save_screenshot(os.path.join(shots, "live.png"))
        print(f"live: loss 1 on 1 -> 2 sent at t = {t_apply:.2f} s; the page shows {cell[0]!r}")

        # A delay with jitter on link 2 -> 1 (the fields take milliseconds).
        Select(d.find_element(By.ID, "f-link")).select_by_value("2-1")
        d.find_element(By.ID, "f-loss").clear()
        d.find_element(By.ID, "f-delay").send_keys("5")
        d.find_element(By.ID, "f-jitter").send_keys("2")
        d.find_element(By.ID, "f-apply").click()
        wait_for("the delay's answer", lambda: "delay" in d.find_element(By.ID, "f-result").text, 20)
        # Requests the monitor must refuse, and nothing of them may reach faults.csv.
        for body, expect in [({"from": 0, "to": 2, "loss_p": 0.5}, "no such link"),
                             ({"from": 1, "to": 2, "loss_p": 2}, "loss_p"),
                             ({"from": 1, "to": 2}, "nothing to change"),
                             ({"from": 1, "to": 2, "speed": 3}, "unknown field"),
                             ({"from": 7, "to": 2, "loss_p": 0.5}, "robots are 0 to 3")]:
            answer = d.execute_async_script(
                "const done = arguments[arguments.length - 1];"
                "fetch('/api/fault', {method: 'POST', body: JSON.stringify(arguments[0])})"
                ".then((r) => r.json().then((j) => done([r.status, j])));", body)
            if answer[0] != 400 or expect not in answer[1].get("error", ""):
                fail(f"POST /api/fault {body}: {answer}, expected 400 and '{expect}'")
        print("live: delay 5 ms, jitter 2 ms on 2 -> 1 sent; 5 bad requests refused with their reasons")

        Select(d.find_element(By.ID, "p-name")).select_by_value("agent3")
        d.find_element(By.ID, "p-restart").click()
        wait_for("the restart's answer", lambda: "restart agent3" in d.find_element(By.ID, "f-result").text, 20)
        # Kill plant3: the page lists it among the dead once its liveliness is lost (0.5 s lease).
        Select(d.find_element(By.ID, "p-name")).select_by_value("plant3")
        d.find_element(By.ID, "p-kill").click()
        wait_for("the kill's answer", lambda: "kill plant3" in d.find_element(By.ID, "f-result").text, 20)
        wait_for("plant3 dead on the page", lambda: "plant3" in d.find_element(By.ID, "c-dead").text, 20)
        print("live: restart of agent3 and kill of plant3 from the page; the page lists plant3 dead")

        wait_for("the end of the run on the page", lambda: js(d, "window.formationView.ended"), DURATION_S + 90)
        d.save_screenshot(os.path.join(shots, "live-ended.png"))
        rc = run.wait(timeout=120)
        if rc != 0:
            fail(f"formation run exited {rc} (see {work}/run.out)")
    finally:
        if run.poll() is None:
            run.send_signal(signal.SIGINT)
            run.wait(timeout=60)
        log.close()

    faults = read_csv(os.path.join(run_dir, "faults.csv"))
    by_view = [r for r in faults if r["source"] == "view"]
    commands = [json.loads(r["command"]) for r in by_view if r["command"].startswith("{")]
    loss = [(r, c) for r, c in zip([r for r in by_view if r["command"].startswith("{")], commands)
            if c.get("loss_p") == 1.0 and (c.get("from"), c.get("to")) == (1, 2)]
    delay = [c for c in commands if (c.get("from"), c.get("to")) == (2, 1) and
             c.get("delay_s") == 0.005 and c.get("jitter_s") == 0.002]
    if len(by_view) != 4 or len(loss) != 1 or len(delay) != 1:
        fail(f"faults.csv: {faults}")
    for command in ("restart agent3", "kill plant3"):
        if not any(r["command"] == command for r in by_view):
            fail(f"faults.csv has no {command}: {faults}")
    t_logged = float(loss[0][0]["t_s"])
    links = {(int(r["from"]), int(r["to"])): r for r in read_csv(os.path.join(run_dir, "links.csv"))}
    l12 = links[(1, 2)]
    expected = (DURATION_S - t_logged) / DT_S  # steps after the fault: all lost
    dropped = int(l12["dropped"])
    # The agents may take the command a little before the monitor logs it (a monitor running
    # late), and a sender that misses ticks publishes fewer samples to lose.
    if not (0.85 * expected <= dropped <= 1.05 * expected + 50):
        fail(f"links.csv 1->2 dropped {dropped}, expected about {expected:.0f} after t = {t_logged} s: {l12}")
    if int(links[(2, 1)]["delayed"]) < 100:  # 5 +- 1 ms on a 10 ms step: most are late
        fail(f"links.csv 2->1 after a 5 ms delay: {links[(2, 1)]}")
    for e in [(1, 0), (0, 1), (2, 1)]:  # the links neither the loss nor the restart touched
        if float(links[e]["delivery_ratio"]) < 0.8:
            fail(f"links.csv {e}: {links[e]}")
    summary = json.load(open(os.path.join(run_dir, "summary.json")))
    events = summary.get("process_events", [])
    if not any(ev.get("process") == "agent3" and ev.get("action") == "restarted" and
               ev.get("source") == "view" for ev in events):
        fail(f"summary.json process_events: no restart of agent3 by the view: {events}")
    killed = [ev for ev in events if ev.get("process") == "plant3" and ev.get("action") == "killed (view)"]
    if len(killed) != 1 or not 0 <= killed[0].get("detected_after_s", -1) < 2.0:
        fail(f"summary.json process_events: the kill of plant3 by the view: {events}")
    print(f"files: faults.csv holds the page's 4 commands (source view, loss at t = {t_logged} s); "
          f"links.csv 1->2 dropped {dropped} of {l12['sent']} (expected ~{expected:.0f}); "
          f"summary.json: agent3 restarted, plant3 killed (detected after "
          f"{killed[0]['detected_after_s']:.3f} s)")
    return run_dir


def replay(formation, run_dir, d, shots):
    out = tempfile.TemporaryFile("w+")
    view = subprocess.Popen([formation, "view", run_dir, "--port", "0"], stdout=out, stderr=subprocess.STDOUT, text=True)
    try:
        def url():
            out.seek(0)
            m = re.search(r"at (http://127\.0\.0\.1:\d+/)", out.read())
            return m.group(1) if m else None
        d.get(wait_for("formation view's address line", url, 30))
        wait_for("the replay's frames", lambda: js(d, "window.formationView.replay !== null && window.formationView.frame !== null"), 30)
        states = read_csv(os.path.join(run_dir, "states.csv"))
        steps = len(states) // 4
        frames = js(d, "window.formationView.replay.frames.length")
        if frames != steps:  # 1401 steps: no thinning below 2000
            fail(f"replay has {frames} frames, states.csv {steps} steps")
        mid = frames // 2
        d.execute_script(f"const s = document.getElementById('slider'); s.value = {mid}; s.dispatchEvent(new Event('input'));")
        f = js(d, "window.formationView.frame")
        rows = [r for r in states if int(r["step"]) == f["k"]]
        if f["k"] != int(states[4 * mid]["step"]) or len(rows) != 4:
            fail(f"slider at {mid}: frame step {f['k']}")
        for r in rows:
            i = int(r["robot"])
            if abs(f["p"][i][0] - float(r["x_m"])) > 1e-9 or abs(f["p"][i][1] - float(r["y_m"])) > 1e-9:
                fail(f"replay frame {f['k']} robot {i}: {f['p'][i]} against states.csv {r['x_m']}, {r['y_m']}")
        shown = d.find_element(By.ID, "replay-time").text
        if f"{f['t']:.2f}" not in shown:
            fail(f"the time label says {shown!r} at t = {f['t']}")
        Select(d.find_element(By.ID, "speed")).select_by_value("10")
        t_before = f["t"]
        d.find_element(By.ID, "play").click()
        wait_for("playback at 10x", lambda: js(d, f"window.formationView.frame.t > {t_before + 1.5}"), 30)
        d.find_element(By.ID, "play").click()  # pause
        d.save_screenshot(os.path.join(shots, "replay.png"))
        print(f"replay: {frames} frames; the slider's frame {f['k']} equals states.csv; play at 10x advanced past t = {t_before + 1.5:.2f} s")
    finally:
        view.send_signal(signal.SIGTERM)
        rc = view.wait(timeout=20)
    if rc != 0:
        fail(f"formation view exited {rc} on SIGTERM")


def start_live(formation, scenario, run_dir, domain, log, extra):
    """formation run --mode realtime --view --view-port 0; the process and the page's address."""
    run = subprocess.Popen(
        [formation, "run", scenario, "--mode", "realtime", "--domain", str(domain), "--out", run_dir,
         "--view", "--view-port", "0", *extra], stdout=log, stderr=subprocess.STDOUT)
    monitor_log = os.path.join(run_dir, "logs", "monitor.log")

    def url():
        try:
            m = re.search(r"live view: (http://127\.0\.0\.1:\d+/)", open(monitor_log).read())
        except OSError:
            return None
        return m.group(1) if m else None
    try:
        return run, wait_for("the monitor's live view line", url, 120)
    except BaseException:  # the run is ours to end
        run.send_signal(signal.SIGINT)
        run.wait(timeout=60)
        raise


def docs_shot(formation, work, domain, out_png):
    """configs/ring20.yaml in realtime with link 3 -> 4 taken down from the page."""
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    tmp = tempfile.mkdtemp(prefix="formation-chromium-")
    d = browser(tmp, "1400,1000")
    log = open(os.path.join(work, "run.out"), "w")
    run, page = start_live(formation, os.path.join(SOURCE_DIR, "configs", "ring20.yaml"),
                           os.path.join(work, "ring20"), domain, log, ["--set", "time.duration_s=40"])
    try:
        d.get(page)
        wait_for("the run at t = 6 s", lambda: js(d, "window.formationView.frame && window.formationView.frame.t > 6"), 180)
        d.find_element(By.ID, "follow").click()
        Select(d.find_element(By.ID, "f-link")).select_by_value("3-4")
        d.find_element(By.ID, "f-down").click()
        edges = [tuple(e) for e in js(d, "window.formationView.run.edges")]
        e34 = edges.index((3, 4))
        wait_for("link 3 -> 4 at 0 % and stale", lambda: js(
            d, f"window.formationView.frame.links[{e34}][0] === 0 && window.formationView.frame.links[{e34}][1] > 2.5"), 30)
        d.execute_script("window.scrollTo(0, 0)")
        d.save_screenshot(out_png)
        print(f"wrote {out_png}")
    finally:
        d.quit()
        shutil.rmtree(tmp, ignore_errors=True)
        if run.poll() is None:
            run.send_signal(signal.SIGINT)
            run.wait(timeout=60)
        log.close()


def main():
    global SOURCE_DIR
    if sys.argv[1] == "--docs-shot":
        formation, SOURCE_DIR, work, domain, out_png = sys.argv[2:7]
        docs_shot(formation, work, int(domain), os.path.abspath(out_png))
        return
    formation, SOURCE_DIR, work, domain = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    for tool in ("/usr/bin/chromium", "/usr/bin/chromedriver"):
        if not os.access(tool, os.X_OK):
            fail(f"{tool} is missing: scripts/setup.sh installs chromium and chromium-driver")
    shutil.rmtree(work, ignore_errors=True)
    shots = os.path.join(work, "screenshots")
    os.makedirs(shots)
    tmp = tempfile.mkdtemp(prefix="formation-chromium-")
    d = browser(tmp)
    try:
        run_dir = live(formation, work, domain, d, shots)
        replay(formation, run_dir, d, shots)
        check_refusals(formation, run_dir)
    finally:
        d.quit()
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"screenshots in {shots}")


if __name__ == "__main__":
    main()
