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
