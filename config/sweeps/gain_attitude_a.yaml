# Gain sweep of the attitude controller's k_R and k_Omega (docs/model.md 4.3) on attitude task (a):
# Omega_d = [pi/2, 0, 0] rad/s from the identity attitude, hover frequency, position uncontrolled,
# ground disabled (docs/model.md 5). Controller tau3 (the proposed one: tau1 = -k_R e_R - k_Omega e_Omega
# plus the sliding-mode and robust terms). Paper gains: k_R = 2, k_Omega = 0.2 (in the grid).
#   flap sweep config/sweeps/gain_attitude_a.yaml --out out/gain_attitude_a
sweep:
  name: gain_attitude_a
  seed: 20240801
  base:
    inline:
      name: gain_attitude_a
      description: attitude task (a), constant roll rate, tau3, gains from the sweep
      robot: default
      duration: 12.0 s
      task: a
      attitude_controller: tau3
      ground: {enabled: false}
      sensor_noise: true
      # Topics the metrics do not read are off: writing them costs more than the physics.
      publish: {aero_elements: 0 Hz, aero_markers: 0 Hz, clock: 0 Hz, joint_states: 0 Hz, induced_velocity: 0 Hz, status: 0 Hz}
  design: grid
  draws: 1
  parameters:
    # Octave steps around the paper's gains (k_R = 2, k_Omega = 0.2), from 1/8 to 2x of each.
    control.attitude_node.k_R: {values: [0.25, 0.5, 1.0, 2.0, 4.0]}
    control.attitude_node.k_Omega: {values: [0.025, 0.05, 0.1, 0.2, 0.4]}
  metrics: [psi_max, psi_rms]
  objective: {metric: psi_rms, goal: min}
