# Seed 001, the paper's manipulator comparison (Table 3 / Fig. 11) in simulation: the mobile
# manipulator (platform eq. 30-32 + 3-link arm eq. 40, coupled both ways, derivations section 9)
# under the dual closed-loop finite-time SMC on the platform (eq. 29 + 39) and the joint
# finite-time SMC (eq. 47-50, paper's gains, model-based gravity feed-forward). The arm follows
# section 4's end-effector path IK(p_e(t)) (eq. 72) in the robot frame, at x_e = 0.25 m (the
# printed 0.4 m is out of reach) for 20 s, starting at rest on it; the platform follows the
# derivations' command: 1 m straight at 0.1 m/s, then an arc of radius 1 m. Compare with
# seed001_arm_smc.yaml (identical but for the tracker type); tests/test_seed001_arm.cpp holds
# the claim (PFSMC's RMS errors about 52 % below SMC's). dt_s = 0.2 ms: the boundary-layer
# gain k_m2/eps_m on M_m^-1 needs a step below ~0.6 ms (derivations section 9).
name: seed001-arm-pfsmc
description: "Seed 001: mobile manipulator, end-effector path of section 4, joint finite-time SMC + platform dual-loop PFSMC"
seed: 1
time: {dt_s: 0.0002, duration_s: 20, substeps: 1}
robots:
  count: 1
  plant: {model: mobile_manipulator}
  tracker: {type: mm_pfsmc, rate_filter_s: 0.01}
  initial: [{x: 0.0, y: 0.0, theta: 0.0}]
graph: {topology: complete}
formation: {shape: explicit, offsets: [[0.0, 0.0]]}
leader: {trajectory: line_arc, start_m: [0.0, 0.0], heading_rad: 0.0, speed_mps: 0.1, ramp_s: 0.0, line_m: 1.0, radius_m: 1.0, turn_rad: 3.141592653589793}
consensus: {order: double, kp: 1.0, kv: 2.0, reference_start: desired}
