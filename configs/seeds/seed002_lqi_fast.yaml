# Seed 002, LQI by the Q_y/R route with a stable cascade: the same run as seed002_mrac.yaml
# (DC-motor WMR +30 %, square 30 m at 3 m/s) with Q_y/R = 2.56e6, i.e. K_r = sqrt(Q_y/R) = 1600,
# K_x = sqrt(2 K_r) = 56.57 (the paper's 9 / 40 is Q_y/R = 1600 and diverges, seed002_lqi.yaml).
# tests/test_seed002.cpp measures over 40 s, per axis [x, y]: ISE [1.02e-3, 1.24e-4] m^2 s,
# IAE [3.35e-2, 2.29e-2] m s, max |e| 0.107 m (MRAC: ISE [1.16e-7, 3.5e-12]).
name: seed002-lqi-fast
description: "Seed 002: DC-motor WMR +30 %, square 30 m at 3 m/s, kinematic law (39) + LQI (K_x 56.6, K_r 1600)"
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
    k_x_1ps: [56.5685, 56.5685]
    k_r_1ps2: [1600.0, 1600.0]
  initial: [{x: 0.0, y: 0.0, theta: 0.0}]
graph: {topology: complete}
formation: {shape: explicit, offsets: [[0.0, 0.0]]}
leader: {trajectory: square, centre_m: [15.0, 15.0], side_m: 30.0, speed_mps: 3.0}
# reference: raw: the tracker follows the path as given, corners and all, as the paper does;
# --set consensus.reference=filtered follows the consensus filter's rounded reference instead.
consensus: {order: double, kp: 1.0, kv: 2.0, reference_start: desired, reference: raw}
