# formation compare examples/plugin/compare: the example plugin's kinds beside seed 000's
# point-robot loop, same robots, graph and leader. The plugin path is relative to this file.
name: plugin-0_direct_linear
description: "seed 000 double integrator: the consensus command is the plant input (tracker direct, law linear)"
plugins: [../build/libexample_kinds.so]
seed: 1
time: {dt_s: 0.01, duration_s: 20}
robots:
  count: 4
  plant: {model: double_integrator}
  tracker: direct
  initial:
    - {x: 0.0, y: 1.5, theta: 0.0}
    - {x: -1.5, y: 3.5, theta: 0.0}
    - {x: 0.5, y: 5.0, theta: 0.0}
    - {x: 2.0, y: 2.0, theta: 0.0}
graph: {topology: ring}
formation: {shape: square, radius_m: 1.0}
leader: {trajectory: circle, centre_m: [0.0, 0.0], radius_m: 3.0, rate_radps: -0.5235987755982988, phase_rad: 1.5707963267948966}
consensus: {order: double, law: linear, kp: 1.0, kv: 2.0}
