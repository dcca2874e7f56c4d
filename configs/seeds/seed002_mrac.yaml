# Seed 002 (Naveed et al.), section V, Table II, perturbed case: the DC-motor WMR (eq. 4-11,
# section V numbers) with Mbar and Fbar 30 % above nominal, driven by the saturated kinematic
# law (39) + direct MRAC (13)-(37) with the paper's gains (m = 10, n = 4, K = diag(1000, 1000),
# a = b = 100). Square of side 30 m (Fig. 2-3 axes) from the lower-left corner at 3 m/s, one lap.
# K dt = 1: the Euler reference model is the deadbeat limit of the sampled loop (needs K dt < 2).
# tests/test_seed002.cpp measures over 40 s, error p_r - h per axis [x, y]:
#   ISE [1.16e-7, 3.5e-12] m^2 s, IAE [1.52e-4, 2.6e-6] m s, max |e| 2.2e-3 m (start from rest);
#   seed002_lqi_fast.yaml: ISE [1.02e-3, 1.24e-4]; seed002_lqi.yaml (paper LQI gains): diverges.
name: seed002-mrac
description: "Seed 002: DC-motor WMR +30 %, square 30 m at 3 m/s, kinematic law (39) + MRAC"
seed: 1
time: {dt_s: 0.001, duration_s: 40, substeps: 1}
robots:
  count: 1
  # input_max: 24 V per motor, assumed (the seed gives no limit): a common supply for a lab WMR
  # of this size; the trackers' anti-windup is in docs/controllers.md.
  plant: {model: dc_motor_wmr, a_m: 0.3, perturbation: 0.3, input_max: 24}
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
