# Robustness Monte Carlo of the proposed controllers (attitude tau3, trajectory u_t1; docs/model.md 4.3,
# 4.5) holding a hover: 200 runs with random steady wind (speed and direction in the horizontal
# plane) and a random mass error of the simulated robot that the controllers do not know about
# (every body's mass and inertia scaled; the controllers keep the nominal robot).
#   flap sweep config/sweeps/robustness_tau3_u_t1.yaml --out out/robustness_tau3_u_t1
#   (shorter first: add --limit 40, then finish with --resume)
sweep:
  name: robustness_tau3_u_t1
  seed: 20240802
  base:
    inline:
      name: robustness_tau3_u_t1
      description: hover at the start point with tau3 + u_t1 under wind and mass error
      robot: default
      duration: 12.0 s
      task: hover
      attitude_controller: tau3
      trajectory_controller: u_t1
      ground: {enabled: true, end_on_contact: true}
      sensor_noise: true
      # Topics the metrics do not read are off: writing them costs more than the physics.
      publish: {aero_elements: 0 Hz, aero_markers: 0 Hz, clock: 0 Hz, joint_states: 0 Hz, induced_velocity: 0 Hz, status: 0 Hz}
  draws: 200
  parameters:
    wind_speed_m_s: {distribution: uniform, low: 0.0, high: 1.0, to_scenario: false}
    wind_dir_rad: {distribution: uniform, low: 0.0, high: 6.283185307179586, to_scenario: false}
    robot_model.mass_scale: {distribution: normal, mean: 1.0, std: 0.05, low: 0.85, high: 1.15}
  derived:
    wind.constant: "[wind_speed_m_s * cos(wind_dir_rad), wind_speed_m_s * sin(wind_dir_rad), 0.0]"
  metrics: [pos_err_max, pos_err_rms, psi_max, psi_rms]
  objective: {metric: pos_err_rms, goal: min}
