#!/usr/bin/python3
"""Tests for tools/plot_run.py on a synthetic run directory.

Run with:  /usr/bin/python3 -m unittest tools/test_plot_run.py
       or  /usr/bin/python3 tools/test_plot_run.py
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "plot_run.py")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PLOTS = ["xy", "errors", "inputs", "consensus"]

STATES_HEADER = ("step,t_s,robot,x_m,y_m,theta_rad,vx_mps,vy_mps,xd_m,yd_m,ux,uy,in0,in1")
METRICS_HEADER = ("step,t_s,leader_x_m,leader_y_m,leader_theta_rad,formation_rms_m,"
                  "formation_max_m,tracking_rms_m,tracking_max_m,consensus_disagreement_m")


def write_synthetic_run(run_dir, n_steps=301, dt=0.05, settling=4.2):
    """3 robots converging exponentially to a triangle around a leader moving on a line."""
    os.makedirs(run_dir, exist_ok=True)
    rng = np.random.default_rng(1)
    t = np.arange(n_steps) * dt
    step = np.arange(n_steps)
    v = np.array([0.4, 0.15])
    leader = np.outer(t, v)                                          # (T, 2)
    ang = np.deg2rad([90.0, 210.0, 330.0])
    offsets = 1.0 * np.stack([np.cos(ang), np.sin(ang)], axis=1)     # (3, 2)
    e0 = rng.uniform(-2.0, 2.0, size=(3, 2))
    decay = np.exp(-t)[:, None]                                      # (T, 1)

    rows = []
    pos = np.empty((3, n_steps, 2))
    for i in range(3):
        pd = leader + offsets[i]
        p = pd + e0[i] * decay
        vel = v + (-e0[i]) * decay
        acc = e0[i] * decay
        theta = np.arctan2(vel[:, 1], vel[:, 0])
        speed = np.hypot(vel[:, 0], vel[:, 1])
        omega = np.gradient(np.unwrap(theta), dt)
        pos[i] = p
        rows.append(np.column_stack([step, t, np.full(n_steps, i), p, theta, vel, pd,
                                     acc, speed, omega]))
    states = np.concatenate(rows)
    states = states[np.lexsort((states[:, 2], states[:, 0]))]        # step-major order
    np.savetxt(os.path.join(run_dir, "states.csv"), states, delimiter=",",
               header=STATES_HEADER, comments="", fmt="%.9g")

    err = np.linalg.norm(e0, axis=1)[None, :] * decay                # (T, 3) |p - p_d|
    rel = []
    for i, j in [(0, 1), (1, 2), (0, 2)]:
        rel.append(np.linalg.norm((pos[i] - pos[j]) - (offsets[i] - offsets[j]), axis=1))
    rel = np.stack(rel, axis=1)
    formation_rms = np.sqrt(np.mean(rel ** 2, axis=1))
    formation_rms[-20:] = 0.0                                        # exercise zero clipping
    metrics = np.column_stack([
        step, t, leader, np.full(n_steps, np.arctan2(v[1], v[0])),
        formation_rms, rel.max(axis=1),
        np.sqrt(np.mean(err ** 2, axis=1)), err.max(axis=1), 0.5 * rel.mean(axis=1),
    ])
    np.savetxt(os.path.join(run_dir, "metrics.csv"), metrics, delimiter=",",
               header=METRICS_HEADER, comments="", fmt="%.9g")

    manifest = {
        "name": "synthetic_triangle",
        "robots": [{"id": i, "plant": "unicycle", "tracker": "kinematic_fl",
                    "input_names": ["Theta_mps", "Omega_radps"]} for i in range(3)],
        "edges": [[0, 1], [1, 0], [1, 2], [2, 1], [2, 0]],
    }
    with open(os.path.join(run_dir, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=2)
    with open(os.path.join(run_dir, "summary.json"), "w") as f:
        json.dump({"rms_formation_error": float(np.sqrt(np.mean(formation_rms ** 2))),
                   "final_formation_error": float(formation_rms[-1]),
                   "settling_time_s": settling}, f, indent=2)


def run_script(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True,
                          timeout=300)


class PlotRunTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="plot_run_test_")
        self.run_dir = os.path.join(self.tmp, "run")
        write_synthetic_run(self.run_dir)

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_writes_four_pngs(self):
        res = run_script(self.run_dir, "--formats", "png", "--snapshots", "5")
        self.assertEqual(res.returncode, 0, msg=res.stderr)
        printed = [line for line in res.stdout.splitlines() if line.strip()]
        self.assertEqual(len(printed), 4, msg=res.stdout)
        for stem in PLOTS:
            path = os.path.join(self.run_dir, "plots", stem + ".png")
            self.assertIn(path, printed)
            self.assertTrue(os.path.isfile(path), path)
            self.assertGreater(os.path.getsize(path), 10 * 1024, path)
            with open(path, "rb") as f:
                self.assertEqual(f.read(8), PNG_SIGNATURE, path)

    def test_one_input_panel_for_single_input_plants(self):
        # The roller-racer's only input is the joint torque: no panel for the in1 column of 0s.
        sys.path.insert(0, os.path.dirname(SCRIPT))
        import plot_run
        self.assertEqual(len(plot_run.plot_inputs(plot_run.Run(self.run_dir)).axes), 2)
        path = os.path.join(self.run_dir, "manifest.json")
        with open(path) as f:
            manifest = json.load(f)
        for r in manifest["robots"]:
            r["input_names"] = ["tau_Nm"]
        with open(path, "w") as f:
            json.dump(manifest, f)
        fig = plot_run.plot_inputs(plot_run.Run(self.run_dir))
        self.assertEqual(len(fig.axes), 1)
        self.assertEqual(fig.axes[0].get_ylabel(), "tau [N·m]")

    def test_null_settling_time_and_no_snapshots(self):
        with open(os.path.join(self.run_dir, "summary.json"), "w") as f:
            json.dump({"rms_formation_error": 0.1, "final_formation_error": 0.0,
                       "settling_time_s": None}, f)
        res = run_script(self.run_dir, "--snapshots", "0")
        self.assertEqual(res.returncode, 0, msg=res.stderr)
        self.assertTrue(os.path.isfile(os.path.join(self.run_dir, "plots", "errors.png")))

    def test_missing_states_csv(self):
        os.remove(os.path.join(self.run_dir, "states.csv"))
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 2)
        self.assertIn("states.csv", res.stderr)

    def test_missing_run_dir(self):
        res = run_script(os.path.join(self.tmp, "does_not_exist"))
        self.assertEqual(res.returncode, 2)
        self.assertIn("does_not_exist", res.stderr)

    def test_missing_column(self):
        path = os.path.join(self.run_dir, "states.csv")
        with open(path) as f:
            lines = f.read().splitlines()
        header = lines[0].split(",")
        drop = header.index("yd_m")
        out = [",".join(c for k, c in enumerate(line.split(",")) if k != drop)
               for line in lines]
        with open(path, "w") as f:
            f.write("\n".join(out) + "\n")
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 2)
        self.assertIn("yd_m", res.stderr)
        self.assertIn("states.csv", res.stderr)

    def write_controller_state(self, header="step,t_s,robot,variable,value"):
        rows = [header]
        for k in range(50):
            for robot in range(3):
                rows.append("%d,%g,%d,reference.p[0],%g" % (k, 0.1 * k, robot, 0.01 * k))
                rows.append("%d,%g,%d,tracker.integral[0],%g" % (k, 0.1 * k, robot,
                                                                 (robot + 1) * (1 - np.exp(-0.1 * k))))
                rows.append("%d,%g,%d,tracker.started,1" % (k, 0.1 * k, robot))
                for j in range(12):  # more than 8 numbers: drawn as a norm
                    rows.append("%d,%g,%d,tracker.w[%d],%g" % (k, 0.1 * k, robot, j, j * 0.001 * k))
        with open(os.path.join(self.run_dir, "controller_state.csv"), "w") as f:
            f.write("\n".join(rows) + "\n")

    def test_controller_state_plot(self):
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 0, msg=res.stderr)
        self.assertNotIn("controller_state", res.stdout)  # no file, no plot
        self.write_controller_state()
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 0, msg=res.stderr)
        path = os.path.join(self.run_dir, "plots", "controller_state.png")
        self.assertIn(path, res.stdout.splitlines())
        with open(path, "rb") as f:
            self.assertEqual(f.read(8), PNG_SIGNATURE, path)
        sys.path.insert(0, os.path.dirname(SCRIPT))
        import plot_run
        groups = plot_run.load_controller_state(
            os.path.join(self.run_dir, "controller_state.csv"))
        self.assertEqual(sorted(groups), ["tracker.integral", "tracker.started", "tracker.w"])
        t, vals, names = groups["tracker.w"][2]
        self.assertEqual(vals.shape, (50, 12))
        self.assertAlmostEqual(vals[49, 11], 11 * 0.001 * 49)
        self.assertEqual(names[3], "tracker.w[3]")

    def test_controller_state_bad_header(self):
        self.write_controller_state(header="step,robot,value")
        res = run_script(self.run_dir)
        self.assertEqual(res.returncode, 2)
        self.assertIn("controller_state.csv", res.stderr)

    def test_help(self):
        res = run_script("--help")
        self.assertEqual(res.returncode, 0)
        self.assertIn("--snapshots", res.stdout)
        self.assertIn("--formats", res.stdout)


if __name__ == "__main__":
    unittest.main()
