#!/usr/bin/python3
"""Tests of the `formation` Python module (python/formation).

    PYTHONPATH=build/python /usr/bin/python3 tests/test_python.py BIN_DIR SOURCE_DIR

BIN_DIR holds the `formation` executable (its outputs are compared with the module's).
"""

import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np

import formation

BIN = SRC = None


def config(name):
    return os.path.join(SRC, "configs", name)


def formation_sim(args, out):
    res = subprocess.run([os.path.join(BIN, "formation"), "sim", *args, "--quiet", "--out", out],
                         capture_output=True, text=True, timeout=300)
    if res.returncode != 0:
        raise AssertionError("formation sim failed: %s%s" % (res.stdout, res.stderr))


class KinematicFl:
    """Seed 000 eq. (28) in Python: v = S^-1 u, S = [[c, -a s], [s, a c]]; the built-in
    kinematic_fl computes the same expression (core/control/tracker.cpp)."""

    def __init__(self, params, plant):
        assert plant["model"] == "unicycle", plant
        self.a = plant["a_m"]

    def compute(self, step):
        c, s = math.cos(step.heading_rad), math.sin(step.heading_rad)
        u0, u1 = step.command
        return [c * u0 + s * u1, (-s * u0 + c * u1) / self.a]


class CountingPd:
    """PD on the virtual reference with a state: the number of steps and the time it ran."""
    state_names = ["steps", "time_s"]
    made_with = []  # the parameters of every object made

    def __init__(self, params, plant):
        self.kp, self.kd = params["kp_1ps2"], params["kd_1ps"]
        CountingPd.made_with.append((dict(params), plant["model"]))

    def initial_state(self):
        return [0.0, 0.0]

    def compute(self, step):
        step.state[0] += 1.0
        step.state[1] += step.dt_s
        return (step.reference_a + self.kp * (step.reference_p - step.position)
                + self.kd * (step.reference_v - step.velocity))


class Failing:
    def __init__(self, params, plant):
        pass

    def compute(self, step):
        if step.t_s > 0.05:
            raise RuntimeError("tracker bug at t = %g" % step.t_s)
        return [0.0, 0.0]


class WrongSize:
    def __init__(self, params, plant):
        pass

    def compute(self, step):
        return []


formation.register_tracker("py_kinematic_fl", KinematicFl, plants=["unicycle"],
                           follows_reference=False, summary="seed 000 eq. (28) in Python")
formation.register_tracker("py_counting_pd", CountingPd, plants=["double_integrator"],
                           params={"kp_1ps2": 9.0, "kd_1ps": 6.0})
formation.register_tracker("py_failing", Failing, plants=["double_integrator"])
formation.register_tracker("py_wrong_size", WrongSize, plants=["double_integrator"])

POINT_SCENARIO = """
name: py-test
time: {dt_s: 0.01, duration_s: 10}
robots:
  count: 3
  plant: {model: double_integrator}
  tracker: %s
  initial: {layout: circle, radius_m: 1.5}
graph: {topology: ring}
formation: {shape: triangle, radius_m: 1.0}
leader: {trajectory: circle, radius_m: 2.0, rate_radps: 0.5}
consensus: {order: double, kp: 1.0, kv: 2.0}
output: {controller_state_every: 10}
"""


class ScenarioTest(unittest.TestCase):
    def test_load_and_resolve(self):
        sc = formation.load_scenario(config("default.yaml"), ["time.duration_s=3"])
        self.assertEqual(sc.robot_count, 4)
        self.assertEqual(sc.steps, 300)
        self.assertEqual(sc.plants, ["dynamic_wmr"] * 4)
        again = formation.parse_scenario(sc.to_yaml(), "resolved")
        self.assertEqual(again.to_yaml(), sc.to_yaml())

    def test_errors_name_the_place(self):
        with self.assertRaises(formation.ScenarioError) as e:
            formation.parse_scenario(POINT_SCENARIO % "direct" + "bogus: 1\n", "bad.yaml")
        self.assertIn("bad.yaml:", str(e.exception))
        self.assertIn("bogus", str(e.exception))
        self.assertIsInstance(e.exception, ValueError)
        with self.assertRaises(formation.ScenarioError):
            formation.load_scenario(config("default.yaml"), ["time.dt_s=-1"])

    def test_catalog(self):
        c = formation.catalog()
        self.assertIn("adp_dob", c["trackers"])
        self.assertIn("py_kinematic_fl", c["trackers"])
        self.assertIn("linear", c["laws"])
        with self.assertRaises(ValueError):  # a name is taken once
            formation.register_tracker("py_kinematic_fl", KinematicFl, plants=["unicycle"])


class SimulateTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="formation_py_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_equals_formation_sim(self):
        """The arrays are what formation sim writes, to the last bit; read_run reads it."""
        args = [config("seed000_square_circle.yaml"), "--set", "time.duration_s=4"]
        out = os.path.join(self.tmp, "sim")
        formation_sim(args, out)
        res = formation.simulate(config("seed000_square_circle.yaml"), ["time.duration_s=4"])
        run = formation.read_run(out)
        self.assertEqual(res.steps, 400)
        self.assertEqual(run.states.shape[0], 401 * res.robots)
        self.assertTrue(np.array_equal(run.position(), res.position))
        self.assertTrue(np.array_equal(run.desired(), res.desired))
        s = run.states.sort_values(["step", "robot"])
        self.assertTrue(np.array_equal(s["in0"].to_numpy().reshape(401, -1), res.input[:, :, 0]))
        for name, values in res.metrics.items():
            self.assertTrue(np.array_equal(run.metrics[name].to_numpy(), values), name)
        for key, value in res.summary.items():
            if key != "wall_time_s":
                self.assertEqual(run.summary[key], value, key)
        self.assertEqual(len(res.links), run.links.shape[0])
        self.assertEqual(run.manifest["mode"], "sim")
        self.assertIsNone(run.plant_state)

    def test_plant_state_holds_every_state_and_the_applied_input(self):
        """plant_state.csv: the plant's whole state and the input it held, by name."""
        out = os.path.join(self.tmp, "ps")
        formation_sim([config("seed000_square_circle.yaml"), "--set", "time.duration_s=4",
                       "--set", "output.plant_state_every=1"], out)
        res = formation.simulate(config("seed000_square_circle.yaml"), ["time.duration_s=4"])
        run = formation.read_run(out)
        robot = run.manifest["robots"][2]
        names = robot["state_names"] + ["applied." + n for n in robot["input_names"]]
        rows = run.plant_state[run.plant_state["robot"] == 2]
        self.assertEqual(list(rows["variable"][:len(names)]), names)
        self.assertEqual(rows.shape[0], 400 * len(names))  # steps 0..399
        applied = run.plant(2, "applied." + robot["input_names"][1]).to_numpy()
        self.assertTrue(np.array_equal(applied, res.input[:400, 2, 1]))  # no faults: as computed

    def test_python_tracker_equals_the_builtin_one(self):
        builtin = formation.simulate(config("seed000_triangle_line.yaml"))
        t0 = time.perf_counter()
        py = formation.simulate(config("seed000_triangle_line.yaml"),
                                ["robots.tracker=py_kinematic_fl"])
        py_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        formation.simulate(config("seed000_triangle_line.yaml"))
        cpp_s = time.perf_counter() - t0
        self.assertEqual(py.trackers, ["py_kinematic_fl"] * 3)
        # The same expression in the same double arithmetic: identical trajectories.
        self.assertTrue(np.array_equal(py.position, builtin.position))
        self.assertTrue(np.array_equal(py.input, builtin.input))
        steps = py.steps * py.robots
        print("\n  Python kinematic_fl: %.0f tracker steps/s (%.1f us each), built-in run %.0fx "
              "faster" % (steps / py_s, 1e6 * py_s / steps, py_s / cpp_s))

    def test_python_tracker_with_state(self):
        sc = formation.parse_scenario(POINT_SCENARIO % "py_counting_pd", "point.yaml")
        res = formation.simulate(sc)
        self.assertLess(res.summary["final_formation_error"], 0.05)  # it converges
        cs = res.controller_state
        self.assertEqual(list(cs["step"][:3]), [0, 10, 20])
        r0 = cs["robots"][0]
        self.assertEqual(r0["names"][-2:], ["tracker.steps", "tracker.time_s"])
        steps, counted = res.state(0, "tracker.steps")
        # After step k the tracker has run k + 1 times (it never halts here).
        self.assertTrue(np.array_equal(counted, steps + 1.0))
        _, t = res.state(2, "tracker.time_s")
        self.assertAlmostEqual(t[-1], 0.01 * (steps[-1] + 1), places=12)
        self.assertEqual(CountingPd.made_with[-1],
                         ({"kp_1ps2": 9.0, "kd_1ps": 6.0}, "double_integrator"))
        # A parameter given in the scenario reaches the factory, one object per robot.
        stiff = formation.parse_scenario(
            POINT_SCENARIO % "{type: py_counting_pd, kp_1ps2: 100.0}", "p.yaml")
        CountingPd.made_with.clear()
        formation.simulate(stiff)
        self.assertEqual(CountingPd.made_with,
                         [({"kp_1ps2": 100.0, "kd_1ps": 6.0}, "double_integrator")] * 3)
        with self.assertRaises(formation.ScenarioError):
            formation.parse_scenario(POINT_SCENARIO % "{type: py_counting_pd, kq: 1}", "q.yaml")

    def test_python_errors_surface(self):
        with self.assertRaises(RuntimeError) as e:
            formation.simulate(formation.parse_scenario(POINT_SCENARIO % "py_failing", "f.yaml"))
        self.assertIn("tracker bug", str(e.exception))
        with self.assertRaises(ValueError) as e:
            formation.simulate(formation.parse_scenario(POINT_SCENARIO % "py_wrong_size", "w.yaml"))
        self.assertIn("returned 0 inputs", str(e.exception))

    def test_compare_equals_the_command_and_takes_python_kinds(self):
        cli = os.path.join(self.tmp, "cli")
        res = subprocess.run([os.path.join(BIN, "formation"), "compare", config("compare"),
                              "--set", "time.duration_s=1", "--no-plot", "--quiet", "--out", cli],
                             capture_output=True, text=True, timeout=300)
        self.assertEqual(res.returncode, 0, res.stderr)
        py = os.path.join(self.tmp, "py")
        md = formation.compare(config("compare"), ["time.duration_s=1"], out=py)
        for name in ("compare.md", "compare.csv"):
            with open(os.path.join(cli, name)) as a, open(os.path.join(py, name)) as b:
                self.assertEqual(a.read(), b.read(), name)
        self.assertEqual(md.count("\n"), 2 + 13 + 2)  # 13 rows, then the trackers left out
        # A folder with a scenario naming a Python tracker: its row is there.
        folder = os.path.join(self.tmp, "mine")
        os.makedirs(folder)
        shutil.copy(config("compare/05_mrac.yaml"), folder)
        with open(os.path.join(folder, "py.yaml"), "w") as f:
            f.write(formation.parse_scenario(POINT_SCENARIO % "py_counting_pd", "p.yaml").to_yaml())
        md = formation.compare(folder, ["time.duration_s=1"])
        lines = md.splitlines()
        self.assertEqual(len(lines), 6)
        self.assertIn("Not compared here (no scenario runs them): direct,", lines[5])
        self.assertNotIn("mrac", lines[5])
        self.assertNotIn("py_", lines[5])  # Python's kinds: the command has none
        self.assertTrue(lines[2].startswith("| 05_mrac | mrac | dc_motor_wmr |"), lines[2])
        self.assertTrue(lines[3].startswith("| py | py_counting_pd | double_integrator |"),
                        lines[3])
        with self.assertRaises(FileNotFoundError):
            formation.compare(os.path.join(self.tmp, "cli", "logs"))

    def test_read_run_errors(self):
        with self.assertRaises(FileNotFoundError):
            formation.read_run(os.path.join(self.tmp, "nothing"))
        os.makedirs(os.path.join(self.tmp, "empty"))
        with self.assertRaises(FileNotFoundError) as e:
            formation.read_run(os.path.join(self.tmp, "empty"))
        self.assertIn("manifest.json", str(e.exception))


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit("usage: test_python.py BIN_DIR SOURCE_DIR [unittest args]")
    BIN, SRC = sys.argv[1], sys.argv[2]
    unittest.main(argv=[sys.argv[0], "-v", *sys.argv[3:]])
