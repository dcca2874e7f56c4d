"""Formation from Python: scenarios, `formation sim` in process, run directories, and
trackers written in Python.

    import formation
    sc = formation.load_scenario("configs/default.yaml", overrides=["time.duration_s=5"])
    res = formation.simulate(sc)            # NumPy arrays, as formation sim computes them
    res.position.shape                      # (steps + 1, robots, 2)
    run = formation.read_run("runs/default-20261217T010000Z")   # pandas DataFrames

A tracker in Python (slow: one Python call per robot per step) is a class with
`compute(step)` returning the plant input, registered as a catalogue kind that scenarios name:

    class Pd:
        def __init__(self, params, plant):
            self.kp, self.kd = params["kp_1ps2"], params["kd_1ps"]
        def compute(self, step):            # step: formation.TrackerStep
            return (step.reference_a + self.kp * (step.reference_p - step.position)
                    + self.kd * (step.reference_v - step.velocity))
    formation.register_tracker("py_pd", Pd, plants=["double_integrator"],
                               params={"kp_1ps2": 9.0, "kd_1ps": 6.0})

A tracker with state gives `initial_state()` (a list of numbers; optionally `state_names`)
and advances `step.state` (a NumPy view, valid during the call) in place.
"""

import json
import os

import numpy as np

from ._formation import (  # noqa: F401  (the public API)
    Scenario,
    ScenarioError,
    TrackerStep,
    catalog,
    load_plugin,
    load_scenario,
    parse_scenario,
)
from . import _formation

_python_trackers = set()  # names registered from this process (the command has none of them)


def register_tracker(*args, **kwargs):
    _formation.register_tracker(*args, **kwargs)
    _python_trackers.add(kwargs["name"] if "name" in kwargs else args[0])


register_tracker.__doc__ = _formation.register_tracker.__doc__

__all__ = [
    "Scenario", "ScenarioError", "TrackerStep", "SimResult", "Run", "catalog", "load_plugin",
    "load_scenario", "parse_scenario", "register_tracker", "simulate", "read_run", "compare",
]


class SimResult:
    """What `formation sim` computes, in memory. Arrays are indexed [step, robot, ...] over the
    steps k = 0..steps (the last row is the final state; its command and input are never
    applied), like states.csv with output.every = 1:

    t_s (T,), leader (T, 3: x, y, theta), position (T, N, 2), heading_rad (T, N),
    velocity (T, N, 2), desired (T, N, 2), command (T, N, 2), input (T, N, inputs);
    metrics: dict of (T,) arrays (the metrics.csv columns); summary: dict (summary.json without
    the link totals); links: list of dicts (links.csv rows); plants, trackers, input_names:
    per robot; controller_state (output.controller_state_every > 0): {"step": (K,),
    "robots": [{"names": [...], "values": (K, n)}]}, as controller_state.csv.
    """

    def __init__(self, raw):
        for key in ("t_s", "leader", "position", "heading_rad", "velocity", "desired",
                    "command", "input", "metrics", "links", "plants", "trackers",
                    "input_names"):
            setattr(self, key, raw[key])
        self.summary = json.loads(raw["summary_json"])
        self.controller_state = raw.get("controller_state")

    @property
    def steps(self):
        return len(self.t_s) - 1

    @property
    def robots(self):
        return self.position.shape[1]

    def tracking_error(self):
        """|p_i - p_i^d| per step and robot, (T, N)."""
        return np.linalg.norm(self.position - self.desired, axis=2)

    def state(self, robot, name):
        """One controller-state number of one robot over the logged steps: (steps, values)."""
        if self.controller_state is None:
            raise ValueError("no controller state: set output.controller_state_every > 0")
        r = self.controller_state["robots"][robot]
        return self.controller_state["step"], r["values"][:, r["names"].index(name)]


def simulate(scenario, overrides=None):
    """Runs `formation sim` in this process (no files written). scenario: a Scenario or a
    path (then overrides are --set's key.path=value)."""
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(os.fspath(scenario), list(overrides or []))
    elif overrides:
        raise ValueError("overrides apply when loading: pass a path, or load_scenario first")
    return SimResult(_formation._simulate(scenario))


class Run:
    """A run directory (`formation sim` or `formation run`) read into pandas: states, metrics,
    links, controller_state, plant_state, faults (each None if not written): DataFrames,
    every number exactly the double that was written;
    manifest, summary: dicts; scenario: the resolved scenario text. position(), desired():
    (T, N, 2) arrays from states.csv."""

    def __init__(self, run_dir):
        import pandas as pd

        self.dir = os.fspath(run_dir)
        if not os.path.isdir(self.dir):
            raise FileNotFoundError("not a run directory: %s" % self.dir)

        def need(name):
            path = os.path.join(self.dir, name)
            if not os.path.isfile(path):
                raise FileNotFoundError("%s: missing %s" % (self.dir, name))
            return path

        def csv(path):
            # round_trip: the files hold the shortest text of each double; pandas' default
            # parser can be one ulp off.
            return pd.read_csv(path, float_precision="round_trip")

        def maybe_csv(name):
            path = os.path.join(self.dir, name)
            return csv(path) if os.path.isfile(path) else None

        with open(need("manifest.json")) as f:
            self.manifest = json.load(f)
        self.states = csv(need("states.csv"))
        self.metrics = csv(need("metrics.csv"))
        self.summary = None  # a run that did not finish has none
        summary = os.path.join(self.dir, "summary.json")
        if os.path.isfile(summary):
            with open(summary) as f:
                self.summary = json.load(f)
        self.links = maybe_csv("links.csv")
        self.controller_state = maybe_csv("controller_state.csv")
        self.plant_state = maybe_csv("plant_state.csv")
        self.faults = maybe_csv("faults.csv")
        with open(need("scenario.yaml")) as f:
            self.scenario = f.read()

    def _columns(self, x, y):
        s = self.states.sort_values(["step", "robot"])
        n = s["robot"].nunique()
        return s[[x, y]].to_numpy().reshape(-1, n, 2)

    def position(self):
        return self._columns("x_m", "y_m")

    def desired(self):
        return self._columns("xd_m", "yd_m")

    def state(self, robot, name):
        """One controller-state number of one robot: a Series indexed by t_s."""
        if self.controller_state is None:
            raise ValueError("%s has no controller_state.csv" % self.dir)
        c = self.controller_state
        rows = c[(c["robot"] == robot) & (c["variable"] == name)]
        return rows.set_index("t_s")["value"]

    def plant(self, robot, name):
        """One plant-state number (e.g. "th2_rad", "applied.tau_2_Nm") of one robot from
        plant_state.csv (output.plant_state_every > 0): a Series indexed by t_s."""
        if self.plant_state is None:
            raise ValueError("%s has no plant_state.csv" % self.dir)
        p = self.plant_state
        rows = p[(p["robot"] == robot) & (p["variable"] == name)]
        return rows.set_index("t_s")["value"]


def read_run(run_dir):
    """Reads a run directory (see Run)."""
    return Run(run_dir)


COMPARE_COLUMNS = [
    ("rms_formation_m", "rms_formation_error"), ("max_formation_m", "max_formation_error"),
    ("final_formation_m", "final_formation_error"), ("rms_tracking_m", "rms_tracking_error"),
    ("final_tracking_m", "final_tracking_error"), ("iae_ms", "iae"), ("ise_m2s", "ise"),
    ("itae_ms2", "itae"), ("control_effort", "control_effort"), ("chattering", "chattering"),
    ("saturated_steps", "saturated_steps"),
]


def compare(directory, overrides=None, out=None):
    """`formation compare DIRECTORY` in this process, so a scenario of the directory may name a
    tracker registered from Python: every *.yaml (sorted by name) through formation.simulate,
    and one table with the command's columns and number format. Returns the table as Markdown
    (the command's compare.md, to the byte); with out, writes out/compare.md and
    out/compare.csv (no run directories, no plot)."""
    directory = os.fspath(directory)
    files = sorted(f for f in os.listdir(directory) if f.endswith((".yaml", ".yml")))
    if not files:
        raise FileNotFoundError("%s: no *.yaml scenario files" % directory)
    scenarios = [load_scenario(os.path.join(directory, f), list(overrides or [])) for f in files]

    def distinct(names):
        return "+".join(dict.fromkeys(names))

    header = ["scenario", "tracker", "plant"] + [c for c, _ in COMPARE_COLUMNS]
    rows = []
    for f, sc in zip(files, scenarios):
        summary = simulate(sc).summary
        rows.append([os.path.splitext(f)[0], distinct(sc.trackers), distinct(sc.plants)]
                    + [str(summary[key]) if isinstance(summary[key], int) else
                       "%.4g" % summary[key] for _, key in COMPARE_COLUMNS])
    md = "|" + "".join(" %s |" % h for h in header) + "\n|"
    md += "".join("---|" if i < 3 else "---:|" for i in range(len(header))) + "\n"
    md += "".join("|" + "".join(" %s |" % c for c in r) + "\n" for r in rows)
    used = {t for sc in scenarios for t in sc.trackers}
    absent = [t for t in catalog()["trackers"] if t not in used and t not in _python_trackers]
    if absent:  # as the command: the catalogue's trackers no scenario ran (Python's not listed)
        md += ("\nNot compared here (no scenario runs them): " + ", ".join(absent) +
               ". docs/controllers.md says why for the seeds' trackers.\n")
    if out is not None:
        os.makedirs(out, exist_ok=True)
        with open(os.path.join(out, "compare.md"), "w") as f:
            f.write(md)
        with open(os.path.join(out, "compare.csv"), "w") as f:
            f.write(",".join(header) + "\n" + "".join(",".join(r) + "\n" for r in rows))
    return md
