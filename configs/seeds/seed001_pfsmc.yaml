# Seed 001, the paper's WMP comparison (Fig. 7 / Table 2) with one robot: the mobile platform
# (eq. 30-32, Table 1 + derivations' inertias) under the proposed dual closed-loop finite-time
# SMC (outer eq. 29, inner eq. 39, paper's gains) on the "linear and rotary" command: 1 m
# straight, a half turn of radius 0.5 m, straight back, 0.1 m/s after a 2 s smooth start.
# Mismatch the tracker does not know: link 3 at 4x its 0.5 kg (+1.5 kg, 0.3 m ahead of C) from
# 5 s on, and the derivations' check disturbance F'_dv = [0.1 + 0.05 sin t, 0.005 cos 0.5t].
# Compare with seed001_smc.yaml (identical but for the tracker type). tests/test_seed001.cpp
# measures RMS x / y / heading errors of 3.5e-6 m / 1.9e-6 m / 5.9e-6 rad here (SMC: 1.0e-5 /
# 5.0e-6 / 9.3e-6); this needs dt_s = 0.001: at 0.005 s the finite-time terms chatter and lose.
name: seed001-pfsmc
description: "Seed 001: platform, linear and rotary command, 4x link-3 payload at 5 s, dual-loop finite-time SMC (PFSMC)"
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
  tracker: {type: pfsmc}
  initial: [{x: 0.0, y: 0.0, theta: 0.0}]
graph: {topology: complete}
formation: {shape: explicit, offsets: [[0.0, 0.0]]}
leader: {trajectory: line_arc, start_m: [0.0, 0.0], heading_rad: 0.0, speed_mps: 0.1, ramp_s: 2.0, line_m: 1.0, radius_m: 0.5, turn_rad: 3.141592653589793}
consensus: {order: double, kp: 1.0, kv: 2.0, reference_start: desired}
