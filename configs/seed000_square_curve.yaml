# Seed 000, section 5B: square formation on the curve x_c = -t, y_c = sin(0.5 t) + 0.5 t + 1,
# the seed's comparison scenario, here with the "traditional method" (dynamic FL, eq. 37, and
# double-integrator consensus, eq. 31-32) on dynamic WMRs without slip.
name: seed000-square-curve
description: "Seed 000 section 5B: square, curved trajectory, dynamic WMR + dynamic FL"
seed: 1
time: {dt_s: 0.01, duration_s: 30, substeps: 2}
robots:
  count: 4
  plant: {model: dynamic_wmr, m_G_kg: 10.0, I_G_kgm2: 0.6, a_m: 0.1, b_m: 0.2, r_m: 0.05}
  tracker: dynamic_fl
  initial:
    - {x: 1.0, y: 0.0, theta: 3.1}
    - {x: 0.0, y: 2.5, theta: 2.0}
    - {x: -1.0, y: 1.0, theta: -2.5}
    - {x: 0.5, y: -1.0, theta: 1.0}
graph: {topology: ring}
formation: {shape: square, radius_m: 1.0}
leader: {trajectory: curve}
consensus: {order: double, kp: 1.0, kv: 2.0}
