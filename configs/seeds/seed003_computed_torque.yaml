# Seed 003 section 6.1: one 2-wheeled robot (eq. 49) follows the programmed motion
# x^2 + y^2 = 1 + 0.2 t (eq. 46a; reference block (48), Phi' + alpha Phi = 0, alpha = 1, and the
# derivations' corrected heading line phi_p = pi/4 + 0.05 t) with the computed-torque law (50),
# sigma1 = sigma2 = 20. The seed gives no physical parameters: m = 2 kg, r = 0.1 m,
# I_theta = m r^2/2, I_phi = m r^2/4 are the derivations' assumptions (section 6).
# The robot starts at rest at the programme's start (1, 0) with a heading error of 0.2 rad
# (theta = pi/4 + 0.2) and a rolling-angle error of 0.5 rad (theta_p0_offset_rad). Expected
# (tests/test_seed003.cpp, ConsensusReferenceFromRestWithErrors, same setup): the joint errors
# decay at the double pole -20 (below 5.4e-7 rad after 1 s), but the Cartesian offset made in
# the transient persists: |p - p_d| = 0.050 m and x^2 + y^2 - (1 + 0.2 t) = 0.225 m^2 at 20 s,
# because (50) tracks joint angles, not the programme's Cartesian constraint.
# Variant (ConsensusReferenceFromRestOnHeading): theta: 0.7853981633974483 and
# theta_p0_offset_rad: 0.0 end on the programme (|p - p_d| = 8.8e-8 m at 20 s).
name: seed003-computed-torque
description: "Seed 003: 2-wheeled robot, programmed motion x^2 + y^2 = 1 + 0.2 t, computed torque sigma = 20, initial heading / rolling errors 0.2 / 0.5 rad"
seed: 1
time: {dt_s: 0.001, duration_s: 20, substeps: 1}
robots:
  count: 1
  plant: {model: two_wheel, m_kg: 2.0, r_m: 0.1, I_theta_kgm2: 0.01, I_phi_kgm2: 0.005}
  tracker: {type: computed_torque, sigma1_1ps: 20.0, sigma2_1ps: 20.0, theta_p0_offset_rad: 0.5}
  initial: [{x: 1.0, y: 0.0, theta: 0.9853981633974483}]
graph: {topology: complete}
formation: {shape: explicit, offsets: [[0.0, 0.0]]}
leader: {trajectory: programmed_motion, r_m: 0.1, alpha_1ps: 1.0, c0_m2: 1.0, c1_m2ps: 0.2, start_angle_rad: 0.0, phi_p0_rad: 0.7853981633974483, w4p0_radps: 0.05}
consensus: {order: double, kp: 1.0, kv: 2.0, reference_start: desired}
