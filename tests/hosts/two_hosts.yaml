# The default scenario (configs/default.yaml, 10 s) on two hosts: the namespace test
# (tests/hosts/netns_run.sh) gives each its own network namespace, joined by a veth pair.
# Robots 2 and 3 have their agent on one side of the veth and their plant on the other, and the
# ring's links 0-3 and 1-2 cross it: UDP, unicast, no shared memory between the two.
name: two_hosts
description: "Seed 000 scenario 2: square, circle trajectory, dynamic WMR + dynamic FL"
seed: 1
time: {dt_s: 0.01, duration_s: 10, substeps: 2}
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
hosts:
  - {name: base, address: 10.231.0.1, runs: [launcher, monitor, leader, plants, agent0, agent1]}
  - {name: field, address: 10.231.0.2, runs: [agent2, agent3]}
