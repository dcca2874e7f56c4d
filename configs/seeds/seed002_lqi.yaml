# Seed 002 (Naveed et al.), section V, Table II, perturbed case, LQI side: the same run as
# seed002_mrac.yaml (DC-motor WMR +30 %, square 30 m at 3 m/s) with the kinematic law (39) +
# LQI (40)-(46) at the paper's gains K_x = 9, K_r = 40 (= LQR with Q_y/R = 1600).
# With m = 10 this cascade is linearly unstable (straight line: s^3 + K_x s^2 + K_r s + K_r m is
# Hurwitz iff K_x > m): the robot spins off the square at the first corner.
# tests/test_seed002.cpp measures ISE [1.0e4, 1.6e4] m^2 s, max |e| 42 m over 40 s.
name: seed002-lqi
description: "Seed 002: DC-motor WMR +30 %, square 30 m at 3 m/s, kinematic law (39) + LQI (K_x 9, K_r 40)"
seed: 1
time: {dt_s: 0.001, duration_s: 40, substeps: 1}
robots:
  count: 1
  # input_max: 24 V per motor, assumed (the seed gives no limit): a common supply for a lab WMR
  # of this size; the trackers' anti-windup is in docs/controllers.md.
  plant: {model: dc_motor_wmr, a_m: 0.3, perturbation: 0.3, input_max: 24}
  tracker:
    type: lqi
    m_1ps: [10.0, 10.0]
    n_mps: [4.0, 4.0]
    k_x_1ps: [9.0, 9.0]
    k_r_1ps2: [40.0, 40.0]
  initial: [{x: 0.0, y: 0.0, theta: 0.0}]
graph: {topology: complete}
formation: {shape: explicit, offsets: [[0.0, 0.0]]}
leader: {trajectory: square, centre_m: [15.0, 15.0], side_m: 30.0, speed_mps: 3.0}
# reference: raw: the tracker follows the path as given, corners and all, as the paper does;
# --set consensus.reference=filtered follows the consensus filter's rounded reference instead.
consensus: {order: double, kp: 1.0, kv: 2.0, reference_start: desired, reference: raw}
