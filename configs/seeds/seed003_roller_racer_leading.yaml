# Seed 003 section 6.2, leading-axle variant of seed003_roller_racer.yaml: the same racer,
# start and controller, but l2 = +0.1 m puts the second axle ahead of the joint in the
# direction of travel (w1 l2 > 0). The zero dynamics phi' ~ (w1 / l2) phi are then unstable
# (derivations section 10): the heading is held (|theta| < 0.024 rad) while the joint folds,
# |phi| = 1.4 rad after 0.34 s (derivations: 0.34 s). Platform 2 swings round until it trails
# (phi -> pi, |phi - pi| < 0.05 rad from 2 s on): folded, it is a trailing racer again, and
# from t1 it turns on a circle of radius w1 / w2 with phi = pi + 0.04 rad. Its speed after the
# fold is set by the torque pulse while b2 passes near 0 (peak 89 N m at 0.38 s, the law
# dividing by b2_min = 1): 1.0016 m/s here, 0.298 m/s with
# `--set robots.tracker.b2_min_1pkgm2=0.001` (peak 572 N m).
# Expected: tests/test_seed003_roller_racer.cpp, LeadingAxleJointFolds (same setup).
# The leader is the trailing racer's circle (seed003_roller_racer.yaml): this racer ends
# 0.08 m from it at 20 s (7.9 m with b2_min = 0.001).
name: seed003-roller-racer-leading
description: "Seed 003 section 6.2: roller-racer with a leading second axle (l2 = +0.1 m), same law: the joint folds within 0.4 s"
seed: 1
time: {dt_s: 0.001, duration_s: 20, substeps: 1}
robots:
  count: 1
  plant: {model: roller_racer, m1_kg: 2.0, I1_kgm2: 0.05, m2_kg: 0.5, I2_kgm2: 0.005, l1_m: 0.3, l2_m: 0.1, d1_kgps: 0.0, d2_kgm2ps: 0.0, initial_speed_mps: 1.0, initial_phi_rad: 0.05}
  tracker: {type: roller_racer_pfl, sigma_1ps: 2.0, t1_s: 5.0, rate_radps: 0.2, theta_d0_rad: 0.0}
  initial: [{x: 0.0, y: 0.0, theta: 0.0}]
graph: {topology: complete}
formation: {shape: explicit, offsets: [[0.0, 0.0]]}
leader: {trajectory: circle, centre_m: [5.007176035, 4.946845855], radius_m: 4.995293983, rate_radps: 0.2, phase_rad: -2.5707963267948966}
consensus: {order: double, kp: 1.0, kv: 2.0}
