# Seed 000, scenario 2: square formation on the line x_c = 3 + 0.75 t, y_c = -2 + 0.5 t.
# Kinematic unicycles, kinematic FL (eq. 28), single-integrator consensus (eq. 25-26) on a ring.
name: seed000-square-line
description: "Seed 000 scenario 2: square, line trajectory, unicycle + kinematic FL"
seed: 1
time: {dt_s: 0.01, duration_s: 20, substeps: 1}
robots:
  count: 4
  plant: {model: unicycle, a_m: 0.1}
  tracker: kinematic_fl
  initial:
    - {x: 0.0, y: 0.0, theta: 0.0}
    - {x: -1.0, y: 1.0, theta: 0.8}
    - {x: -2.0, y: -1.0, theta: 3.0}
    - {x: 1.0, y: -3.0, theta: -1.2}
graph: {topology: ring}
formation: {shape: square, radius_m: 1.0}
leader: {trajectory: line, start_m: [3.0, -2.0], velocity_mps: [0.75, 0.5]}
consensus: {order: single, kp: 1.0}
