# Seed 002 (Naveed et al.), section V, nominal case (Fig. 2, 4): seed002_mrac.yaml with the
# perturbation off. tests/test_seed002.cpp measures over 40 s, per axis [x, y]:
#   ISE [1.10e-7, 2.9e-13] m^2 s, IAE [1.49e-4, 8.8e-7] m s, RMS |e| 5.2e-5 m, max |e| 1.5e-3 m.
name: seed002-mrac-nominal
description: "Seed 002: DC-motor WMR nominal, square 30 m at 3 m/s, kinematic law (39) + MRAC"
seed: 1
time: {dt_s: 0.001, duration_s: 40, substeps: 1}
robots:
  count: 1
  # input_max: 24 V per motor, assumed (the seed gives no limit): a common supply for a lab WMR
  # of this size; the trackers' anti-windup is in docs/controllers.md.
  plant: {model: dc_motor_wmr, a_m: 0.3, perturbation: 0.0, input_max: 24}
  tracker:
    type: mrac
    m_1ps: [10.0, 10.0]
    n_mps: [4.0, 4.0]
    k_ref_1ps: [1000.0, 1000.0]
    gain_theta: 100.0
    gain_theta_r: 100.0
  initial: [{x: 0.0, y: 0.0, theta: 0.0}]
graph: {topology: complete}
formation: {shape: explicit, offsets: [[0.0, 0.0]]}
leader: {trajectory: square, centre_m: [15.0, 15.0], side_m: 30.0, speed_mps: 3.0}
# reference: raw: the tracker follows the path as given, corners and all, as the paper does;
# --set consensus.reference=filtered follows the consensus filter's rounded reference instead.
consensus: {order: double, kp: 1.0, kv: 2.0, reference_start: desired, reference: raw}
