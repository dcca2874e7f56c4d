# The example plugin's kinds in a formation: four double integrators hold a square around the
# seed-000 circle with PD tracking of their references (tracker pd_reference) and a consensus
# command limited to 2 m/s^2 (law saturated). The circle alone needs 0.82 m/s^2 and the
# robots start up to 4 m from their places: at max_norm 1.5 they never settle. The plugin path is relative to this file:
# build the plugin into examples/plugin/build first (see CMakeLists.txt), or override it with
# --set plugins=[path/to/libexample_kinds.so].
name: example_plugin
description: "Example plugin: PD reference tracking, saturated linear consensus"
plugins: [build/libexample_kinds.so]
seed: 1
time: {dt_s: 0.01, duration_s: 20}
robots:
  count: 4
  plant: {model: double_integrator}
  tracker: {type: pd_reference, kp_1ps2: 9.0, kd_1ps: 6.0}
  initial:
    - {x: 0.0, y: 1.5, theta: 0.0}
    - {x: -1.5, y: 3.5, theta: 0.0}
    - {x: 0.5, y: 5.0, theta: 0.0}
    - {x: 2.0, y: 2.0, theta: 0.0}
graph: {topology: ring}
formation: {shape: square, radius_m: 1.0}
leader: {trajectory: circle, centre_m: [0.0, 0.0], radius_m: 3.0, rate_radps: -0.5235987755982988, phase_rad: 1.5707963267948966}
consensus: {order: double, law: saturated, max_norm: 2.0, kp: 1.0, kv: 2.0}
