# The default scenario (configs/default.yaml) on the containers of docker/compose.yaml: the
# launcher, monitor and leader in container base, each robot's agent and plant in a container of
# its own, on the compose file's bridge network 172.28.0.0/24. Edit the two together.
name: docker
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
hosts:
  - {name: base, address: 172.28.0.10, runs: [launcher, monitor, leader]}
  - {name: robot0, address: 172.28.0.20, runs: [robot0]}
  - {name: robot1, address: 172.28.0.21, runs: [robot1]}
  - {name: robot2, address: 172.28.0.22, runs: [robot2]}
  - {name: robot3, address: 172.28.0.23, runs: [robot3]}
output: {dir: /runs}
