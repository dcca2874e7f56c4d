# Fault injection on the default scenario: every agent-to-agent link is delayed
# (50 ms + uniform jitter up to 40 ms, no reordering) and loses bursts (Gilbert-Elliott),
# robots 0 and 1 are cut off from 2 and 3 from t = 8 s to t = 10 s, and the link from
# robot 3 to robot 0 is down from 12 s to 14 s. Lockstep runs of it equal `formation sim`.
name: faults-demo
description: "Default square on the circle with delayed, bursty, partitioned neighbour links"
seed: 7
time: {dt_s: 0.01, duration_s: 30, substeps: 2}
robots:
  count: 4
  plant: {model: dynamic_wmr, m_G_kg: 10.0, I_G_kgm2: 0.6, a_m: 0.1, b_m: 0.2, r_m: 0.05}
  tracker: dynamic_fl
  initial:
    - {x: 0.0, y: 1.5, theta: 0.0}
    - {x: -1.5, y: 3.5, theta: 1.5}
    - {x: 0.5, y: 5.0, theta: 3.0}
    - {x: 2.0, y: 2.0, theta: -1.0}
graph: {topology: ring}
formation: {shape: square, radius_m: 1.0}
leader: {trajectory: circle, centre_m: [0.0, 0.0], radius_m: 3.0, rate_radps: -0.5235987755982988, phase_rad: 1.5707963267948966}
consensus: {order: double, kp: 1.0, kv: 2.0}
network:
  applies_to: [neighbour]
  delay_s: 0.05
  jitter: uniform
  jitter_s: 0.04
  reorder: false
  loss: gilbert_elliott
  ge_p_fail: 0.02
  ge_p_recover: 0.25
  ge_loss_good: 0.01
  ge_loss_bad: 0.8
  partitions:
    - {robots: [0, 1], start_s: 8.0, end_s: 10.0}
  links:
    - {kind: neighbour, from: 3, to: 0, delay_s: 0.05, jitter: uniform, jitter_s: 0.04, reorder: false, outages: [{start_s: 12.0, end_s: 14.0}]}
# Scheduled link changes (sim, lockstep and realtime alike): at 16 s the link 1 -> 2 starts
# losing half its messages with 0.2 s delay; at 20 s every link is perfect again.
faults:
  - {at_s: 16.0, link: {kind: neighbour, from: 1, to: 2}, loss_p: 0.5, delay_s: 0.2}
  - {at_s: 20.0, link: all, clear: true}
