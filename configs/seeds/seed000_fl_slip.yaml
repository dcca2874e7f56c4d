# Seed 000 section 5B with wheel slip and external disturbance: the "traditional method" for the
# comparison with seed000_adp_slip.yaml (identical but for the tracker): dynamic feedback
# linearisation of the slip-free model (SlipWmrFlTracker), each robot's measured point driven
# by the consensus law (31)-(32); slip and disturbance are not compensated.
# Slip and disturbance, the same on every robot (the signals of the derivations' closed-loop
# check, section 3): gamma' = 0.03 [sin 2t, cos 1.5t] m/s, eta' = 0.02 sin 1.2t m/s,
# tau_d = 0.02 [sin 0.5t, cos 0.4t] N m (frequencies below in Hz).
name: seed000-fl-slip
description: "Seed 000 section 5B with slip: square, curve, slip WMR + dynamic FL of the slip-free model"
seed: 1
time: {dt_s: 0.01, duration_s: 120, substeps: 2}
robots:
  count: 4
  plant:
    model: slip_wmr
    m_G_kg: 10.0
    I_G_kgm2: 0.5
    m_W_kg: 0.5
    I_W_kgm2: 2.5e-3
    I_D_kgm2: 1.25e-3
    a_m: 0.05
    b_m: 0.15
    r_m: 0.05
    slip:
      gamma_rate_right_mps: {kind: sinusoid, amplitude: 0.03, frequency_hz: 0.3183099}
      gamma_rate_left_mps: {kind: sinusoid, amplitude: 0.03, frequency_hz: 0.2387324, phase_rad: 1.5707963}
      eta_rate_mps: {kind: sinusoid, amplitude: 0.02, frequency_hz: 0.1909859}
      torque_right_Nm: {kind: sinusoid, amplitude: 0.02, frequency_hz: 0.0795775}
      torque_left_Nm: {kind: sinusoid, amplitude: 0.02, frequency_hz: 0.0636620, phase_rad: 1.5707963}
  tracker: dynamic_fl
  initial:
    - {x: 1.0, y: 0.0, theta: 3.1}
    - {x: 0.0, y: 2.5, theta: 2.0}
    - {x: -1.0, y: 1.0, theta: -2.5}
    - {x: 0.5, y: -1.0, theta: 1.0}
graph: {topology: ring}
formation: {shape: square, radius_m: 1.0}
leader: {trajectory: curve}
consensus: {order: double, kp: 1.0, kv: 2.0, reference_start: robot}
