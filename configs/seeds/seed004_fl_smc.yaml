# Seed 004 (Boubaker et al. 2025), section 7.1, baseline: one Pioneer with an added payload
# (theta x [1.5, 1.5, 1.5, 1.2, 1.5, 1.2] for the whole run, unknown to the controller) on a
# hexagon (circumradius 2 m, 0.2 m/s; size and speed are not in the seed), tracked by feedback
# linearisation + SMC (eq. 14) on the nominal Table 1 model. The robot starts at rest at the
# origin, 2 m from the hexagon's first vertex. Compare with seed004_flnn.yaml (same run, FLNN
# switched on at 75 s): tests/test_seed004.cpp measures MSE over [75, 150 s) 2.79e-3 m^2 here
# against 2.89e-4 m^2 with the FLNN.
name: seed004-fl-smc
description: "Seed 004: Pioneer with payload on a hexagon, FL + SMC (eq. 14)"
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
    type: fl_smc
    kappa_per_s: [2.0, 2.0]
    gamma_per_s: [1.0, 1.0]
    kappa_sigma_mps2: [0.02, 0.02]
  initial: [{x: 0.0, y: 0.0, theta: 0.0}]
graph: {topology: complete}
formation: {shape: explicit, offsets: [[0.0, 0.0]]}
leader: {trajectory: hexagon, centre_m: [0.0, 0.0], radius_m: 2.0, speed_mps: 0.2}
# reference: raw: the tracker follows the path as given, corners and all, as the paper does;
# --set consensus.reference=filtered follows the consensus filter's rounded reference instead.
consensus: {order: double, kp: 1.0, kv: 2.0, reference_start: desired, reference: raw}
