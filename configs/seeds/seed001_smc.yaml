# Seed 001, the paper's baseline for the WMP comparison (Fig. 7 / Table 2) with one robot: the
# mobile platform (eq. 30-32) under the dual closed-loop SMC without the finite-time terms
# (seed 001 Remark 3: eq. 29 and 39 with k_vo3 = k_vi3 = 0, all other gains as PFSMC) on the
# "linear and rotary" command: 1 m straight, a half turn of radius 0.5 m, straight back, 0.1 m/s
# after a 2 s smooth start. Mismatch the tracker does not know: link 3 at 4x its 0.5 kg
# (+1.5 kg, 0.3 m ahead of C) from 5 s on, and the derivations' check disturbance
# F'_dv = [0.1 + 0.05 sin t, 0.005 cos 0.5t]. Identical to seed001_pfsmc.yaml but for the
# tracker type; tests/test_seed001.cpp measures RMS x / y / heading errors of 1.0e-5 m /
# 5.0e-6 m / 9.3e-6 rad here (PFSMC: 3.5e-6 / 1.9e-6 / 5.9e-6).
name: seed001-smc
description: "Seed 001: platform, linear and rotary command, 4x link-3 payload at 5 s, dual-loop SMC without the finite-time terms (SMC)"
seed: 1
time: {dt_s: 0.001, duration_s: 40, substeps: 1}
robots:
  count: 1
  plant:
    model: platform
    payload_kg: 1.5
    payload_at_s: 5.0
    payload_offset_m: [0.3, 0.0]
    disturbance_force_N: [0.1, 0.05, 1.0, 0.0]
    disturbance_torque_Nm: [0.0, 0.005, 0.5, 1.5707963267948966]
  tracker: {type: smc}
  initial: [{x: 0.0, y: 0.0, theta: 0.0}]
graph: {topology: complete}
formation: {shape: explicit, offsets: [[0.0, 0.0]]}
leader: {trajectory: line_arc, start_m: [0.0, 0.0], heading_rad: 0.0, speed_mps: 0.1, ramp_s: 2.0, line_m: 1.0, radius_m: 0.5, turn_rad: 3.141592653589793}
consensus: {order: double, kp: 1.0, kv: 2.0, reference_start: desired}
