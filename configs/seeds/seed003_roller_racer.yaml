# Seed 003 section 6.2: the roller-racer (eq. 51-53a; model, corrected (54) and controller of
# the derivations, section 10) with the partial feedback linearising law on w2 and computed
# torque on the heading programme theta_d = 0 for t < t1, 0.2 (t - t1) from t1 = 5 s on,
# sigma = 2. The seed gives no numbers: m1 = 2 kg, I1 = 0.05 kg m^2, m2 = 0.5 kg,
# I2 = 0.005 kg m^2, l1 = 0.3 m, l2 = -0.1 m (second axle trailing the joint), D = 0 are the
# derivations' assumptions. The racer starts at 1 m/s with joint angle 0.05 rad: the law only
# steers, it cannot bring the racer up to speed.
# Expected (tests/test_seed003_roller_racer.cpp, TrailingAxleSettlesOnACircle and
# ConfigRunsTheClaim, same setup): |theta - theta_d| = 5e-13 rad after 40 s, w2 = 0.2 rad/s,
# w1 = 0.99906 m/s, phi = 0.0400 rad, |tau| < 2e-14 N m after 40 s (peak 0.038 N m), and P1 on a
# circle of radius w1 / w2 = 4.9953 m (fit residual 6e-13 m; derivations: 4.995 m).
# The tracker ignores the consensus command and the leader (it follows its own heading
# programme); the leader here is the circle and phase P1 settles on (centre and radius fitted
# to `formation sim` over 40-60 s), so summary.json's final tracking error is P1's distance
# from that circle point: 3.2e-10 m (the 5 s straight run and the turn-in come first).
# Variant: seed003_roller_racer_leading.yaml (l2 = +0.1 m: the joint folds).
name: seed003-roller-racer
description: "Seed 003 section 6.2: roller-racer, trailing second axle, PFL on w2 + computed torque on theta_d = 0.2 (t - 5), sigma = 2: settles on a circle of radius w1/w2 = 5 m"
seed: 1
time: {dt_s: 0.001, duration_s: 60, substeps: 1}
robots:
  count: 1
  plant: {model: roller_racer, m1_kg: 2.0, I1_kgm2: 0.05, m2_kg: 0.5, I2_kgm2: 0.005, l1_m: 0.3, l2_m: -0.1, d1_kgps: 0.0, d2_kgm2ps: 0.0, initial_speed_mps: 1.0, initial_phi_rad: 0.05}
  tracker: {type: roller_racer_pfl, sigma_1ps: 2.0, t1_s: 5.0, rate_radps: 0.2, theta_d0_rad: 0.0}
  initial: [{x: 0.0, y: 0.0, theta: 0.0}]
graph: {topology: complete}
formation: {shape: explicit, offsets: [[0.0, 0.0]]}
leader: {trajectory: circle, centre_m: [5.007176035, 4.946845855], radius_m: 4.995293983, rate_radps: 0.2, phase_rad: -2.5707963267948966}
consensus: {order: double, kp: 1.0, kv: 2.0}
