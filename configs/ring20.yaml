# Twenty single-integrator points on a ring hold a regular 20-gon around a leader on a circle
# (the 42-process launch test: 20 plants, 20 agents, leader, monitor).
name: ring20
description: "20 single integrators, ring graph, 20-gon formation, circle trajectory"
seed: 1
time: {dt_s: 0.01, duration_s: 15}
robots:
  count: 20
  plant: {model: single_integrator}
  initial: {layout: circle, radius_m: 4.0, centre_m: [1.0, 0.0]}
graph: {topology: ring}
formation: {shape: polygon, radius_m: 2.0}
leader: {trajectory: circle, radius_m: 3.0, rate_radps: 0.3}
consensus: {order: single, kp: 1.0}
