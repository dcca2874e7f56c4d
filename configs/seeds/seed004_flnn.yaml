# Seed 004 (Boubaker et al. 2025), section 7.1, Fig. 3-7: the same run as seed004_fl_smc.yaml
# (Pioneer with payload, hexagon of circumradius 2 m at 0.2 m/s, robot starting 2 m away) with
# FL + SMC + FLNN (eq. 21-37): the two-layer tanh network (m = 5, random initial weights, seed 1)
# is switched on at 75 s, as in the paper. tests/test_seed004.cpp measures MSE over [75, 150 s)
# 2.89e-4 m^2 against 2.79e-3 m^2 for FL + SMC alone; max weight norms |w| 0.32, |W| 0.90.
name: seed004-flnn
description: "Seed 004: Pioneer with payload on a hexagon, FL + SMC + FLNN on at 75 s (eq. 21-37)"
seed: 1
time: {dt_s: 0.01, duration_s: 150, substeps: 1}
robots:
  count: 1
  plant:
    model: pioneer
    theta: [0.3037, 0.2768, -0.0004018, 0.9835, -0.003818, 1.0725]
    a_m: 0.2
    payload_at_s: 0.0
    payload_theta_scale: [1.5, 1.5, 1.5, 1.2, 1.5, 1.2]
  tracker:
    type: fl_smc_nn
    kappa_per_s: [2.0, 2.0]
    gamma_per_s: [1.0, 1.0]
    kappa_sigma_mps2: [0.02, 0.02]
    nn_on_s: 75.0
    hidden_neurons: 5
    Gamma_w: 20.0
    H: 2.0
    eta: 0.01
    w_init_std: 0.01
    W_init_std: 0.1
    nn_seed: 1
  initial: [{x: 0.0, y: 0.0, theta: 0.0}]
graph: {topology: complete}
formation: {shape: explicit, offsets: [[0.0, 0.0]]}
leader: {trajectory: hexagon, centre_m: [0.0, 0.0], radius_m: 2.0, speed_mps: 0.2}
# reference: raw: the tracker follows the path as given, corners and all, as the paper does;
# --set consensus.reference=filtered follows the consensus filter's rounded reference instead.
consensus: {order: double, kp: 1.0, kv: 2.0, reference_start: desired, reference: raw}
