# Process faults in a realtime run: agent 2 is killed at t = 6 s and restarted at t = 9 s;
# its plant halts on the stale command, its neighbours hold its last state (stale_neighbour:
# hold), and the formation recovers after the restart. Run with --mode realtime.
name: process-faults
description: "Seed 000 scenario 2: square, circle trajectory, dynamic WMR + dynamic FL"
seed: 1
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
realtime: {stale_timeout_s: 0.05, stale_neighbour: hold}
faults:
  - {at_s: 6.0, kill: agent2}
  - {at_s: 9.0, restart: agent2}
