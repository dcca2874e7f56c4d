# Seed 001, Table 3's baseline: seed001_arm_pfsmc.yaml with the conventional SMC, i.e. every
# finite-time term dropped (Remark 3: k_vo3 = k_vi3 = k_m3 = 0), same gains otherwise.
name: seed001-arm-smc
description: "Seed 001: mobile manipulator, end-effector path of section 4, joint SMC + platform dual-loop SMC (no finite-time terms)"
seed: 1
time: {dt_s: 0.0002, duration_s: 20, substeps: 1}
robots:
  count: 1
  plant: {model: mobile_manipulator}
  tracker: {type: mm_smc, rate_filter_s: 0.01}
  initial: [{x: 0.0, y: 0.0, theta: 0.0}]
graph: {topology: complete}
formation: {shape: explicit, offsets: [[0.0, 0.0]]}
leader: {trajectory: line_arc, start_m: [0.0, 0.0], heading_rad: 0.0, speed_mps: 0.1, ramp_s: 0.0, line_m: 1.0, radius_m: 1.0, turn_rad: 3.141592653589793}
consensus: {order: double, kp: 1.0, kv: 2.0, reference_start: desired}
