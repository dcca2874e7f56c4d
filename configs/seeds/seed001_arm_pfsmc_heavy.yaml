# Seed 001 section 4.1's robustness case: seed001_arm_pfsmc.yaml with link 3 four times as heavy
# (m_3_factor: 4, its mass and inertias; 2.0 kg) while the tracker's feed-forward keeps the
# nominal arm (0.5 kg). The derivations (section 9) find that the paper's gains cannot hold
# joint 2 on the path then (RMS 1.4 rad SMC, 0.96 rad PFSMC): the extra gravity torque (about
# 3.5 N m) is beyond the reaching terms. What does hold is Fig. 8(c)'s qualitative part: PFSMC's
# joint-3 error after 10 s is below SMC's. tests/test_seed001_arm.cpp, Seed001ArmRobustness.
name: seed001-arm-pfsmc-heavy
description: "Seed 001: mobile manipulator, end-effector path of section 4, joint finite-time SMC + platform dual-loop PFSMC; link 3 four times as heavy (section 4.1), unknown to the tracker"
seed: 1
time: {dt_s: 0.0002, duration_s: 20, substeps: 1}
robots:
  count: 1
  plant: {model: mobile_manipulator, m_3_factor: 4.0}
  tracker: {type: mm_pfsmc, rate_filter_s: 0.01}
  initial: [{x: 0.0, y: 0.0, theta: 0.0}]
graph: {topology: complete}
formation: {shape: explicit, offsets: [[0.0, 0.0]]}
leader: {trajectory: line_arc, start_m: [0.0, 0.0], heading_rad: 0.0, speed_mps: 0.1, ramp_s: 0.0, line_m: 1.0, radius_m: 1.0, turn_rad: 3.141592653589793}
consensus: {order: double, kp: 1.0, kv: 2.0, reference_start: desired}
