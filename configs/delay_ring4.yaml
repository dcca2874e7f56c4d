# Delay study: symmetric uniform delay in single-integrator consensus without a leader on the
# 4-ring, x_i' = sum_j a_ij (x_j(t - tau) - x_i(t - tau)) (Olfati-Saber and Murray, IEEE TAC
# 49(9), 2004, Thm. 10): stable iff tau < pi / (2 lambda_max(L)). Sweep it with
#   formation sweep configs/delay_ring4.yaml --vary network.delay_s=0:0.02:0.6 --seeds 5 --metric formation_growth_rate
# dt is 1 ms so that the delay, rounded to whole steps in lockstep, resolves the boundary.
name: delay-ring4
description: "Symmetric uniform delay, single-integrator consensus, no leader, 4-ring"
seed: 1
time: {dt_s: 0.001, duration_s: 30}
robots:
  count: 4
  plant: {model: single_integrator}
  initial:
    - {x: 1.0, y: 0.0}
    - {x: -0.5, y: 0.3}
    - {x: 2.0, y: -1.0}
    - {x: 0.0, y: 0.5}
graph: {topology: ring}
formation: {shape: explicit, offsets: [[0, 0], [0, 0], [0, 0], [0, 0]]}
leader: {trajectory: line, start_m: [0, 0], velocity_mps: [0, 0]}
consensus: {order: single, kp: 0}
network: {applies_to: [neighbour], delay_s: 0.2, symmetric_delay: true}
output: {every: 10}
