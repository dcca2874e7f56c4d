#!/usr/bin/python3
"""Writes configs/compare/*.yaml: every tracker of the catalogue (and seed 000's dynamic FL) on
the same formation task, so `formation compare configs/compare` prints one comparable table.

Task: 4 robots, square formation of radius 1 m rotating with the leader, ring graph,
double-integrator consensus (kp = 1, kv = 2) whose virtual reference starts at each robot; the
leader drives a circle of radius 4 m at 0.3 m/s; the robots start 0.2-0.4 m off their slots
with small heading errors; 60 s at dt = 1 ms. Each robot carries its seed's model mismatch
(slip + disturbance, payload, +30 % parameters), unknown to its controller.

Every tracker but seed 003's roller-racer law (roller_racer_pfl): this task needs each robot to
hold a slot, and that law steers only (the racer's forward speed is zero dynamics), so there is
no common task for it (docs/controllers.md; its own task: configs/seeds/seed003_roller_racer.yaml).
Seed 001's mobile manipulator is here as a formation of end effectors (12_mm_end_effector: the
plant's end_effector_output, mm_kanayama_smc: the platform follows its slot less the arm's home
offset, the arm makes up the platform's error). mm_smc and mm_pfsmc are not: their platform law
is smc / pfsmc (rows 02, 03), whose outer loop keeps the robots' lateral start offsets, and
their arm's own task (section 4's end-effector path in the robot frame) has no counterpart on
the other robots and needs a 0.2 ms control period (configs/seeds/seed001_arm_{smc,pfsmc}.yaml).

Run from the repository root: /usr/bin/python3 tools/make_compare_configs.py
"""
import pathlib

OUT = pathlib.Path(__file__).resolve().parent.parent / "configs" / "compare"

# Actuator limits (robots.plant.input_max), where no seed gives one: realistic values for robots
# of each seed's size, documented in docs/controllers.md ("All trackers on one formation task"):
# slip_wmr 2 N m per wheel (10 kg, 5 cm wheels: 80 N of traction), platform 3 N m per wheel
# (5 kg, 7.5 cm wheels), dc_motor_wmr 24 V (seed 002's configs), two_wheel 2 N m per wheel,
# pioneer 1.2 m/s and 5.24 rad/s (300 deg/s: the Pioneer 3-DX's maximum speeds), and the
# mobile manipulator 3 N m per wheel and 2 / 6 / 2 N m at the joints.
PLANTS = {
    "slip_wmr": """{model: slip_wmr, m_G_kg: 10.0, I_G_kgm2: 0.5, m_W_kg: 0.5, I_W_kgm2: 2.5e-3, I_D_kgm2: 1.25e-3, a_m: 0.05, b_m: 0.15, r_m: 0.05,
        slip: {gamma_rate_right_mps: {kind: sinusoid, amplitude: 0.03, frequency_hz: 0.3183099},
               gamma_rate_left_mps: {kind: sinusoid, amplitude: 0.03, frequency_hz: 0.2387324, phase_rad: 1.5707963},
               eta_rate_mps: {kind: sinusoid, amplitude: 0.02, frequency_hz: 0.1909859},
               torque_right_Nm: {kind: sinusoid, amplitude: 0.02, frequency_hz: 0.0795775},
               torque_left_Nm: {kind: sinusoid, amplitude: 0.02, frequency_hz: 0.0636620, phase_rad: 1.5707963}},
        input_max: 2.0}""",
    "platform": "{model: platform, payload_kg: 1.5, payload_at_s: 5.0, payload_offset_m: [0.3, 0.0], "
                "disturbance_force_N: [0.1, 0.05, 1.0, 0.0], disturbance_torque_Nm: [0.0, 0.005, 0.5, 1.5707963], "
                "input_max: 3.0}",
    "dc_motor_wmr": "{model: dc_motor_wmr, a_m: 0.3, perturbation: 0.3, input_max: 24}",
    "two_wheel": "{model: two_wheel, payload_kg: 0.5, payload_time_s: 5.0, input_max: 2.0}",
    "pioneer": "{model: pioneer, payload_at_s: 0.0, payload_theta_scale: [1.5, 1.5, 1.5, 1.2, 1.5, 1.2], "
               "input_max: [1.2, 5.24]}",
    # End effectors hold the slots; link 3 twice its nominal mass (a load in the gripper); joint
    # 2 holds about 3.1 N m of gravity with the heavier link 3.
    "mobile_manipulator": "{model: mobile_manipulator, end_effector_output: true, initial_ee_m: [0.22, 0.0, 0.13], "
                          "m_3_factor: 2.0, input_max: [3.0, 3.0, 2.0, 6.0, 2.0]}",
}

TRACKERS = {
    # name: (plant, tracker value, what it is)
    "adp_dob": ("slip_wmr", "{type: adp_dob}", "seed 000 ADP + disturbance observer"),
    "dynamic_fl": ("slip_wmr", "dynamic_fl", "seed 000 dynamic feedback linearisation (the seed's baseline)"),
    "smc": ("platform", "{type: smc}", "seed 001 dual-loop SMC"),
    "pfsmc": ("platform", "{type: pfsmc}", "seed 001 dual-loop finite-time SMC"),
    "kanayama_smc": ("platform", "{type: kanayama_smc}", "seed 001 Kanayama + inner finite-time SMC"),
    "mrac": ("dc_motor_wmr", "{type: mrac}", "seed 002 kinematic law (39) + MRAC"),
    "lqi": ("dc_motor_wmr", "{type: lqi, k_x_1ps: [56.5685, 56.5685], k_r_1ps2: [1600.0, 1600.0]}",
            "seed 002 kinematic law (39) + LQI (stable gains: the paper's K_x = 9, K_r = 40 diverge with m = 10)"),
    "computed_torque": ("two_wheel", "{type: computed_torque}", "seed 003 computed torque"),
    "fl_smc": ("pioneer", "{type: fl_smc}", "seed 004 FL + SMC"),
    "fl_smc_nn": ("pioneer", "{type: fl_smc_nn, nn_on_s: 20.0}", "seed 004 FL + SMC + FLNN (on at 20 s)"),
}

INITIAL = """    - {x: 0.7, y: -4.2, theta: 0.3}
    - {x: 0.2, y: -2.8, theta: -0.2}
    - {x: -1.3, y: -3.9, theta: 0.1}
    - {x: 0.1, y: -5.3, theta: 0.0}"""

COMMON = """graph: {topology: ring}
formation: {shape: square, radius_m: 1.0}
leader: {trajectory: circle, centre_m: [0.0, 0.0], radius_m: 4.0, rate_radps: 0.075, phase_rad: -1.5707963267948966}
consensus: {order: double, kp: 1.0, kv: 2.0, reference_start: robot}
"""


def write(stem, description, robots_block, count=4, common=COMMON, initial=INITIAL):
    text = (f"# Generated by tools/make_compare_configs.py: {description}.\n"
            f"name: compare-{stem.replace('_', '-')}\n"
            f"description: \"{description}\"\n"
            "seed: 1\n"
            "time: {dt_s: 0.001, duration_s: 60, substeps: 1}\n"
            f"robots:\n  count: {count}\n" + robots_block + "  initial:\n" + initial + "\n" + common)
    (OUT / f"{stem}.yaml").write_text(text)


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    for i, (name, (plant, tracker, what)) in enumerate(TRACKERS.items()):
        block = f"  plant: {PLANTS[plant]}\n  tracker: {tracker}\n"
        write(f"{i:02d}_{name}", f"{what} on {plant}, square formation on a circle", block)
    mixed = [("slip_wmr", "adp_dob"), ("platform", "kanayama_smc"), ("dc_motor_wmr", "mrac"),
             ("pioneer", "fl_smc_nn")]
    block = f"  plant: {PLANTS[mixed[0][0]]}\n  tracker: {TRACKERS[mixed[0][1]][1]}\n  per_robot:\n"
    for robot, (plant, tracker) in enumerate(mixed[1:], start=1):
        block += f"    - robot: {robot}\n      plant: {PLANTS[plant]}\n      tracker: {TRACKERS[tracker][1]}\n"
    write(f"{len(TRACKERS):02d}_mixed", "one robot of each of seeds 000, 001, 002, 004 in one formation", block)

    # The other six trackers in one hexagonal formation (6 robots, ring).
    mixed = [("two_wheel", "computed_torque"), ("platform", "pfsmc"), ("platform", "smc"),
             ("dc_motor_wmr", "lqi"), ("pioneer", "fl_smc"), ("slip_wmr", "dynamic_fl")]
    block = f"  plant: {PLANTS[mixed[0][0]]}\n  tracker: {TRACKERS[mixed[0][1]][1]}\n  per_robot:\n"
    for robot, (plant, tracker) in enumerate(mixed[1:], start=1):
        block += f"    - robot: {robot}\n      plant: {PLANTS[plant]}\n      tracker: {TRACKERS[tracker][1]}\n"
    initial = "\n".join(
        f"    - {{x: {x:.3f}, y: {y:.3f}, theta: {th}}}"
        for x, y, th in [(1.7, -4.1, 0.2), (0.6, -2.9, -0.1), (-0.9, -2.6, 0.0),
                         (-1.6, -4.2, 0.1), (-0.5, -5.5, -0.2), (0.9, -5.2, 0.0)])
    common = COMMON.replace("formation: {shape: square, radius_m: 1.0}", "formation: {shape: polygon, radius_m: 1.5}")
    write(f"{len(TRACKERS) + 1:02d}_mixed_six", "seeds 000 (FL), 001 (SMC, PFSMC), 002 (LQI), 003, 004 (FL + SMC) in one hexagon",
          block, count=6, common=common, initial=initial)

    block = f"  plant: {PLANTS['mobile_manipulator']}\n  tracker: {{type: mm_kanayama_smc}}\n"
    write(f"{len(TRACKERS) + 2:02d}_mm_end_effector",
          "seed 001 mobile manipulators, Kanayama + SMC platform and joint finite-time SMC; the end "
          "effectors hold the square formation on a circle", block)


if __name__ == "__main__":
    main()
