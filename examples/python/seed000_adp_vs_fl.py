#!/usr/bin/python3
"""Seed 000's comparison from Python: ADP + disturbance observer against dynamic feedback
linearisation on four slipping wheeled robots (docs/controllers.md, `adp_dob`), then a tracker
written in Python run in the same simulator.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/seed000_adp_vs_fl.py --out /tmp/ex

Cells (# %%) run top to bottom, as in a notebook. Writes OUT/adp_vs_fl.png and
OUT/critic_weights.png and prints a table; exits 1 if the seed's claim (ADP beats FL under
slip) does not hold.
"""

# %% Setup: the module, the shipped scenarios, an output folder
import argparse
import math
import os
import sys
import time

import numpy as np

import formation

parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
here = os.path.dirname(os.path.abspath(__file__))
# examples/python/ -> configs/ in the source tree, and share/formation/examples/python/ ->
# share/formation/configs/ when installed.
default_configs = os.path.normpath(os.path.join(here, "..", "..", "configs"))
if not os.path.isdir(default_configs):
    default_configs = None
parser.add_argument("--configs", default=default_configs,
                    help="the shipped configs/ (default: beside this script)")
parser.add_argument("--out", default="example-output", help="where the figures go")
args = parser.parse_args()
if args.configs is None:
    sys.exit("no configs/ found beside the script: give --configs")
os.makedirs(args.out, exist_ok=True)


def config(name):
    return os.path.join(args.configs, name)


# %% The two controllers on the same robots: identical scenarios but for the tracker
adp = formation.simulate(config("seeds/seed000_adp_slip.yaml"),
                         ["output.controller_state_every=10"])
fl = formation.simulate(config("seeds/seed000_fl_slip.yaml"))
print("robots %d, %d steps of %.3g s; trackers %s and %s"
      % (adp.robots, adp.steps, adp.t_s[1], adp.trackers[0], fl.trackers[0]))


# %% The seed's measure, over 80-120 s (after the critic learned from zero with 60 s of
# probing): formation and tracking RMS
def window_rms(res, name, t0=80.0):
    values = res.metrics[name][res.t_s >= t0]
    return math.sqrt(np.mean(values ** 2))


rows = []
for label, res in (("ADP + DOB (adp_dob)", adp), ("dynamic FL (dynamic_fl)", fl)):
    rows.append((label, 1e3 * window_rms(res, "formation_rms_m"),
                 1e3 * window_rms(res, "tracking_rms_m"), res.summary["control_effort"]))
print("\n| controller | formation RMS 80-120 s (mm) | tracking RMS 80-120 s (mm) | effort |")
print("|---|---|---|---|")
for label, f, t, e in rows:
    print("| %s | %.3g | %.3g | %.4g |" % (label, f, t, e))
print("(docs/controllers.md: 1.12 / 5.45 mm formation, 1.83 / 38.2 mm tracking)")
claim = rows[0][1] < rows[1][1] and rows[0][2] < rows[1][2]
print("seed 000's claim, ADP beats FL under slip:", "reproduced" if claim else "NOT reproduced")

# %% Figure: formation and tracking error against time, both controllers
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
for res, label, style in ((adp, "ADP + DOB", "-"), (fl, "dynamic FL", "--")):
    axes[0].semilogy(res.t_s, res.metrics["formation_rms_m"], style, label=label)
    axes[1].semilogy(res.t_s, res.metrics["tracking_rms_m"], style, label=label)
axes[0].set_ylabel("formation RMS (m)")
axes[1].set_ylabel("tracking RMS (m)")
axes[1].set_xlabel("t (s)")
axes[0].set_title("seed 000 under wheel slip: ADP + DOB against dynamic FL")
for ax in axes:
    ax.grid(True, alpha=0.3)
    ax.legend()
fig.savefig(os.path.join(args.out, "adp_vs_fl.png"), dpi=110, bbox_inches="tight")
print("wrote", os.path.join(args.out, "adp_vs_fl.png"))

# %% The ADP critic weights, from the controllers' explicit state (controller_state)
fig, ax = plt.subplots(figsize=(7, 3.5))
for robot in range(adp.robots):
    steps, w = adp.state(robot, "tracker.critic_w[0]")
    ax.plot(adp.t_s[steps], w, label="robot %d" % robot)
ax.set_xlabel("t (s)")
ax.set_ylabel("critic weight W[0]")
ax.axhline(0.4765, color="black", ls="--", lw=0.8, label="Riccati solution 0.4765")
ax.axvline(60.0, color="grey", ls=":", lw=0.8, label="probing ends")
ax.set_title("ADP critic: first weight, learned online from zero")
ax.grid(True, alpha=0.3)
ax.legend(fontsize=8)
fig.savefig(os.path.join(args.out, "critic_weights.png"), dpi=110, bbox_inches="tight")
print("wrote", os.path.join(args.out, "critic_weights.png"))


# %% A tracker in Python: seed 000 eq. (28) (kinematic feedback linearisation), registered
# as a catalogue kind and named by a scenario like any built-in tracker
class KinematicFl:
    def __init__(self, params, plant):
        self.a = plant["a_m"]  # the unicycle's look-ahead distance

    def compute(self, step):  # v = S^-1 u, S = [[c, -a s], [s, a c]]
        c, s = math.cos(step.heading_rad), math.sin(step.heading_rad)
        u0, u1 = step.command
        return [c * u0 + s * u1, (-s * u0 + c * u1) / self.a]


formation.register_tracker("example_py_kinematic_fl", KinematicFl, plants=["unicycle"],
                           follows_reference=False, summary="seed 000 eq. (28), in Python")
scenario = config("seed000_triangle_line.yaml")
t0 = time.perf_counter()
builtin = formation.simulate(scenario)
t_builtin = time.perf_counter() - t0
t0 = time.perf_counter()
python = formation.simulate(scenario, ["robots.tracker=example_py_kinematic_fl"])
t_python = time.perf_counter() - t0
gap = np.max(np.abs(python.position - builtin.position))
calls = python.steps * python.robots
print("\nPython kinematic FL against the built-in one: largest position difference %.3g m; "
      "%.2f s against %.3f s (%.1f us per tracker call, %.0fx slower)"
      % (gap, t_python, t_builtin, 1e6 * t_python / calls, t_python / t_builtin))

sys.exit(0 if claim and gap == 0.0 else 1)
