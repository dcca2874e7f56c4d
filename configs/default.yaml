# Default scenario of the README: four dynamic WMRs (seed 000 eq. 16) hold a square around a
# virtual leader on the seed's circle x_c = 3 sin(pi t / 6), y_c = 3 cos(pi t / 6), with dynamic
# feedback linearisation (eq. 37) and double-integrator consensus (eq. 31-32) on a ring.
name: default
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
