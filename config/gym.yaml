# Gymnasium environments (flap_sim.gym: flap_sim/Hover-v0; flap_tools.gym: flap_tools/Task-v0 with
# the paper's tasks and the torque + thrust action). Schema: flap_sim.gym.GYM_SCHEMA. docs/gym.md.
gym:
  # One environment step: one controller period. The control nodes tick every 10 ms
  # (config/control.yaml control_period_s); the simulator steps 1 ms (robot physics.timestep) of
  # `substeps` MuJoCo steps, so one environment step runs 10 simulator steps, and the observation
  # holds the newest IMU and pose samples a controller would have at that tick.
  control_period: 10 ms
  # Default scenario (config/scenarios/): start pose, ground, sensor noise, seed; its controllers
  # are not used (the agent is the controller).
  scenario: hover
  reward:
    # Per step: reward = -min(cost, cost_cap), cost = position_weight |p - p_d|
    #   + attitude_weight Psi(R_d, R) (Psi = tr(I - R_d^T R) / 2, 0..2), from the ground truth at
    #   the end of the step. A run that ends early (ground, runaway, non-finite state) also gets
    #   -cost_cap for every step it did not fly, so crashing never pays more than flying.
    position_weight: 1.0         # 1/m
    attitude_weight: 1.0
    cost_cap: 2.0
  # python -m flap_tools.examples.tune_hover_pd (docs/gym.md): random search over the position PD
  # gains (k_p, k_v; start: u_t1's K_p and K_v in config/control.yaml) of a hover policy with a fixed
  # attitude PD (tau1's k_R, k_Omega), on flap_tools/Task-v0 task hover with the torque action.
  tune_hover_pd:
    k_p: 0.8                     # 1/s^2, position gain (start point)
    k_v: 0.5                     # 1/s, velocity gain (start point)
    k_R: 2.0                     # attitude gain (torque units per unit of e_R)
    k_Omega: 0.2                 # rate gain (torque units per rad/s)
    rate_time_constant: 0.1 s    # low-pass of the body rates (the flapping shakes them at ~14 Hz)
    spread: 0.5                  # standard deviation of the log-normal step
    evaluations: 24
    episodes: 2                  # seeds per candidate
    episode_duration: 3 s
