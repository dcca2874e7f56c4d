# Seed 000 section 5B with wheel slip and external disturbance: square formation of 4 slip WMRs
# on the curve x_c = -t, y_c = sin(0.5 t) + 0.5 t + 1, the seed's proposed method: ADP critic
# (eq. 52-62) + nonlinear disturbance observer (50)-(51) + torque (46), each robot following its
# agent's virtual double integrator (eq. 30), driven by the consensus law (31)-(32).
# seed000_fl_slip.yaml is this file with `tracker: dynamic_fl` (the "traditional method", dynamic
# FL of the slip-free model, no slip compensation).
# The critic learns online from zero weights (seed 000 eq. 57-62). Probing schedule: for
# t < 60 s each channel of the ADP's input u_r gets 4 sines of 1 m/s^2 each
# (adp_probing_signal, derivations section 3), then none; the comparison with dynamic FL is
# over 80-120 s, after learning. The weights are logged every 100 steps
# (controller_state.csv, tracker.critic_w[0..9]) and plotted (plots/controller_state.png).
# seed000_adp_slip_pretrained.yaml starts the critic at the Riccati weights instead.
# Slip and disturbance, the same on every robot (the signals of the derivations' closed-loop
# check, section 3): gamma' = 0.03 [sin 2t, cos 1.5t] m/s, eta' = 0.02 sin 1.2t m/s,
# tau_d = 0.02 [sin 0.5t, cos 0.4t] N m (frequencies below in Hz).
name: seed000-adp-slip
description: "Seed 000 section 5B with slip: square, curve, slip WMR + ADP/DOB (l = 30 1/s), critic learned online from zero with 60 s of probing"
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
  tracker:
    type: adp_dob
    lambda_1ps: 1.0
    observer_gain_1ps: 30.0
    critic_weights_init: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    probe_amplitude_mps2: 1.0
    probe_end_s: 60.0
  initial:
    - {x: 1.0, y: 0.0, theta: 3.1}
    - {x: 0.0, y: 2.5, theta: 2.0}
    - {x: -1.0, y: 1.0, theta: -2.5}
    - {x: 0.5, y: -1.0, theta: 1.0}
graph: {topology: ring}
formation: {shape: square, radius_m: 1.0}
leader: {trajectory: curve}
consensus: {order: double, kp: 1.0, kv: 2.0, reference_start: robot}
output: {controller_state_every: 100}
