#!/usr/bin/python3
"""A tracker written in Python, compared with the seeds' trackers on `formation compare`'s task
(configs/compare: four robots, square formation, circle), the table `formation compare`
prints, computed in process with formation.simulate.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/compare_trackers.py

The Python tracker drives a double integrator (the seeds' robots are wheeled), so the row
compares the controller on an ideal robot with theirs on their robots: the same graph,
formation, leader and initial positions.
"""

import argparse
import glob
import os
import time

import numpy as np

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

extra = ["time.duration_s=%g" % args.duration] if args.duration else []
columns = ["rms_formation_error", "final_formation_error", "rms_tracking_error",
           "control_effort"]
rows = []
for path in sorted(glob.glob(os.path.join(args.configs, "compare", "*.yaml"))):
    sc = formation.load_scenario(path, extra)
    t0 = time.perf_counter()
    res = formation.simulate(sc)
    rows.append((os.path.basename(path)[:-5], "+".join(sorted(set(res.trackers))),
                 "+".join(sorted(set(res.plants))), res.summary, time.perf_counter() - t0))
mine = formation.load_scenario(os.path.join(args.configs, "compare", "00_adp_dob.yaml"),
                               extra + ["robots.plant={model: double_integrator}",
                                        "robots.tracker=py_filtered_pd"])
t0 = time.perf_counter()
res = formation.simulate(mine)
rows.append(("python", "py_filtered_pd", "double_integrator", res.summary,
             time.perf_counter() - t0))

print("| scenario | tracker | plant | " + " | ".join(columns) + " | wall (s) |")
print("|---" * (len(columns) + 4) + "|")
for name, tracker, plant, summary, wall in rows:
    print("| %s | %s | %s | %s | %.2f |" % (name, tracker, plant,
                                           " | ".join("%.4g" % summary[c] for c in columns), wall))
python_wall = rows[-1][4]
calls = (mine.steps + 1) * mine.robot_count
print("\npy_filtered_pd: %d Python calls in %.2f s (%.1f us each)" % (calls, python_wall,
                                                                      1e6 * python_wall / calls))
