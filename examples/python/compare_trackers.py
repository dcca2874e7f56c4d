#!/usr/bin/python3
"""A tracker written in Python, compared with the seeds' trackers on `formation compare`'s task
(configs/compare: four robots, square formation, circle): the table `formation compare`
prints, computed in process by formation.compare over a folder holding the seeds' scenarios
and one naming the Python tracker.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/compare_trackers.py

The Python tracker drives a double integrator (the seeds' robots are wheeled), so the row
compares the controller on an ideal robot with theirs on their robots: the same graph,
formation, leader and initial positions.
"""

import argparse
import glob
import os
import shutil
import tempfile
import time

import formation

here = os.path.dirname(os.path.abspath(__file__))
parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
parser.add_argument("--configs", default=os.path.normpath(os.path.join(here, "..", "..", "configs")),
                    help="the shipped configs/ (default: beside this script)")
parser.add_argument("--duration", type=float, default=None, help="shorten every run (s)")
args = parser.parse_args()


class FilteredPd:
    """PD tracking of the agent's virtual reference (seed 000 eq. 30): u = a_r + kp (p_r - p)
    + kd (v_r - v_f), where v_f is the measured velocity low-passed with time constant tau_s:
    the filter is the tracker's state (two numbers, logged as tracker.v_f[0], tracker.v_f[1])."""

    state_names = ["v_f[0]", "v_f[1]"]

    def __init__(self, params, plant):
        self.kp, self.kd, self.tau = params["kp_1ps2"], params["kd_1ps"], params["tau_s"]

    def initial_state(self):
        return [0.0, 0.0]

    def compute(self, step):
        v_f = step.state  # a view: updated in place
        v_f += (step.dt_s / (self.tau + step.dt_s)) * (step.velocity - v_f)
        return (step.reference_a + self.kp * (step.reference_p - step.position)
                + self.kd * (step.reference_v - v_f))


formation.register_tracker("py_filtered_pd", FilteredPd, plants=["double_integrator"],
                           params={"kp_1ps2": 9.0, "kd_1ps": 6.0, "tau_s": 0.02},
                           summary="PD on the virtual reference with a filtered velocity")

# The seeds' scenarios of formation compare, and one more naming the Python tracker: the same
# task (00_adp_dob's graph, formation, leader, start) on double integrators, written as a file.
folder = tempfile.mkdtemp(prefix="compare_trackers_")
for path in glob.glob(os.path.join(args.configs, "compare", "*.yaml")):
    shutil.copy(path, folder)
mine = formation.load_scenario(os.path.join(folder, "00_adp_dob.yaml"),
                               ["name=python", "robots.plant={model: double_integrator}",
                                "robots.tracker=py_filtered_pd"])
with open(os.path.join(folder, "python.yaml"), "w") as f:
    f.write(mine.to_yaml())

# formation compare, in this process (the command's table to the byte; it cannot load Python
# kinds, this can).
extra = ["time.duration_s=%g" % args.duration] if args.duration else []
t0 = time.perf_counter()
print(formation.compare(folder, extra), end="")
wall = time.perf_counter() - t0
count = len(glob.glob(os.path.join(folder, "*.yaml")))
shutil.rmtree(folder)

# How slow the Python tracker is: its scenario alone.
t0 = time.perf_counter()
res = formation.simulate(formation.load_scenario(os.path.join(args.configs, "compare",
                                                              "00_adp_dob.yaml"),
                                                 extra + ["robots.plant={model: double_integrator}",
                                                          "robots.tracker=py_filtered_pd"]))
python_wall = time.perf_counter() - t0
calls = res.steps * res.robots
print("\n%d scenarios in %.1f s; py_filtered_pd alone: %d Python calls in %.2f s (%.1f us each)"
      % (count, wall, calls, python_wall, 1e6 * python_wall / calls))
