# Flight-control gains and limits (MODEL.md section 4; paper values unchanged), in the ROS
# `node: {ros__parameters: ...}` shape. Read by flap_control.params (schemas with units and ranges)
# for the nodes and for the embedded ControlStack alike. Robot properties (mass, f_hover, frequency
# band) are NOT here: they come from the robot's config (trim study).
filter_node:
  ros__parameters:
    w_n: 50.26548245743669          # rad/s, 2 pi 8 (MODEL.md 4.1)
    zeta: 0.8                       # 1
    max_gap_s: 0.1                  # s, longer IMU gap restarts the filter
    publish_period_s: 0.01          # s, publish filtered rates once per control tick (0: every sample)
    input_timeout_s: 0.1            # s, unused by the filter (kept for the common guard)
eso_node:
  ros__parameters:
    G_p: [20.0, 20.0, 20.0]         # MODEL.md 4.4
    G_v: [10.0, 10.0, 10.0]
    G_z: [5.0, 5.0, 5.0]
    rho_e: 0.5
    max_gap_s: 0.2                  # s, longer pose gap restarts the observer
    max_dt_s: 0.02                  # s, longest interval integrated (a longer one is clipped)
    step_s: 0.001                   # s, internal Euler step: 1 kHz (MODEL.md 4.4) even on 100 Hz mocap
    publish_period_s: 0.01          # s, publish odom/disturbance once per control tick (0: every sample)
    input_timeout_s: 0.1            # s, thrust command older than this -> observer uses hover thrust
reference_node:
  ros__parameters:
    task: hover                     # name in config/tasks.yaml
    control_period_s: 0.01          # s, control tick (MODEL.md 1: controller 10 ms)
    start_delay_s: 0.0              # s, task clock starts this long after the first pose
    input_timeout_s: 0.1            # s, pose older than this at a tick -> reported
trajectory_node:
  ros__parameters:
    controller: u_t1                # u_t1 | u_t2 | u_t3 (MODEL.md 4.5)
    control_period_s: 0.01
    input_timeout_s: 0.1            # s, odom older than this at a tick -> hold safe outputs
    u_t1:
      K_s: [1.0, 1.0, 1.0]
      K_p: [0.8, 0.8, 0.8]
      K_v: [0.5, 0.5, 0.5]
      K_ep: [10.0, 10.0, 10.0]
      K_ev: [0.5, 0.5, 0.5]
      K_eI: [0.01, 0.01, 0.01]
      K_Ip: [0.8, 0.8, 0.8]
      K_Iv: [0.5, 0.5, 0.5]
      c_s: 2.0
      rho_s: 0.5
      e_Ib: 2.0
    u_t2:
      K_ep2: [10.0, 10.0, 10.0]
      K_p2: [0.8, 0.8, 0.8]
      K_ev2: [1.0, 1.0, 1.0]
      feedforward: true             # add v_d_dot + g e3 (MODEL.md's form has none and cannot hover)
    u_t3:
      K_s3: [0.5, 0.5, 0.5]
      K_v3: [0.5, 0.5, 0.5]
      K_ep3: [8.0, 8.0, 8.0]
      K_ev3: [0.5, 0.5, 0.5]
    desired_attitude:
      eps_k: 1.0e-9                 # 1, regulariser of the tilt formula (MODEL.md 4.6)
      u_min_m_s2: 1.0e-3            # m/s^2, below: keep the last tilt
      v_min_m_s: 1.0e-3             # m/s, below: keep the last heading
    tracker:
      K_wf: 8.0                     # 1/s (MODEL.md 4.6)
      k_Rf: 120.0                   # 1/s^2
      G_f: [1.0, 1.0, 1.0]
      dt_s: 0.001                   # s, 1 kHz
    g_m_s2: 9.81
    frequency_max_hz: 0.0           # Hz, controller's top frequency; 0 = the robot's band top (trim study)
    # Default: the paper's values ('paper'). With the simulator's converged integration (8 substeps,
    # config/robot.yaml) they hover the simulated X-wing (tau1 + u_t2: |e_p| RMS 0.18-0.20 m after 4 s,
    # seeds 1-3). 'xwing_sim' below was found while the simulator ran 4 substeps, which was not
    # converged in free flight (thrust 0.80 of held); kept for comparison only, not the default.
    # Gain sets (flap_control.params.resolve_gain_set): the values above are the paper's ('paper');
    # a set lists only what it changes. 'xwing_sim' is for the shipped simulated X-wing (measured in
    # free flight, README flap_control "What flies"): the trim study's band top (f_hover + 4 =
    # 18.1 Hz, thrust = weight with the body HELD) is too low in free flight, where the body's recoil
    # takes ~40 % of the thrust (cycle-mean thrust 0.22-0.24 N < weight 0.265 N at 14-18 Hz, held:
    # 0.27-0.42 N); ~19 Hz lifts it and attitude is lost above ~19.5 Hz (stroke rocking), so 19 Hz.
    gain_set: paper
    gain_sets:
      xwing_sim:
        frequency_max_hz: 19.0
attitude_node:
  ros__parameters:
    controller: tau3                # tau1 | tau2 | tau3 (MODEL.md 4.3)
    control_period_s: 0.01
    input_timeout_s: 0.1            # s, pose/rates older than this at a tick -> neutral actuators
    use_rate_filter: true           # false: use the raw /flap/imu rates (bench comparison)
    G: [1.0, 1.0, 1.0]
    c: 11.0
    k_R: 2.0
    k_Omega: 0.2
    delta_b: 0.2
    eps: 0.1
    k_J: 0.1
    sigma: 20.0
    J0: 1.0e-4                      # kg m^2, Jbar(0) = J0 I
    k_v: 0.15
    rho_v: 0.5
    allocation:                     # MODEL.md 4.7 (authors' gains and limits; pitch sign checked, below)
      # Sign check in simulation (fixed body, cycle-averaged aero moment at f_hover): both biases
      # +0.2 rad (dorsal) give +5.0 mN m about body Y, -0.2 give -5.7; so a positive pitch torque
      # command needs a dorsal (positive) pitch command: k_pitch = +1. The authors' -1 pitches this
      # model the wrong way (their bias sign convention differs). Yaw (+0.3: left -, right + gives
      # +6.3 mN m about Z) and roll (-0.5: rudder +0.3 gives -0.24 mN m about X) keep the authors' signs.
      k_pitch: 1.0
      pitch_limit: 0.7              # rad
      k_yaw: 0.3
      yaw_limit: 0.3                # rad
      k_roll: -0.5
      roll_limit: 0.8               # rad
      rudder_limit: 0.7853981633974483   # rad, pi/4 (roll torque monotonic)
      bias_limit: 0.7853981633974483     # rad, pi/4
      rudder_sign: 1.0              # +1: roll_cmd > 0 -> positive rudder joint angle
      differential_axis: 2          # body axis the left/right bias difference serves (paper: 2 = Z, yaw)
      rudder_axis: 0                # body axis the rudder serves (paper: 0 = X, roll)
      pitch_trim: 0.0               # rad, both biases at zero torque
      rudder_trim: 0.0              # rad, rudder at zero torque
    # Default 'paper' (see trajectory_node): with the converged simulator the paper's axes and gains
    # fly (hover test in tests/control). 'xwing_sim' was measured at 4 substeps (unconverged free
    # flight) and is kept for comparison only.
    # Gain sets (see trajectory_node): the values above are the paper's ('paper'). 'xwing_sim' keeps
    # the paper's controller gains and changes only the allocation, for the simulated X-wing as
    # measured in FREE flight (README flap_control "What flies"; tests/control/test_control_closed_loop.py):
    #  * axes: a left/right bias difference rolls the free robot about body X (right - left = +0.2 rad:
    #    +0.22 rad about X after 71 ms, ~0 about Z) and the rudder yaws it about Z (+0.3 rad: +0.17 rad
    #    about Z, -0.07 about X), the reverse of the paper's allocation (the held-body mean aero moments,
    #    +12.8 mN m about Z for the difference and -0.49 mN m about X for the rudder, do not predict
    #    the free response); so differential_axis 0, rudder_axis 2 and k_roll > 0 (rudder + -> +Z).
    #  * scale: with the paper's k_R 2, k_Omega 0.2 and allocation gains 1, 0.3, 0.5 the body rocks
    #    +-5..10 rad/s at the flapping frequency and the biases saturate on it (servo slew pi/3 per
    #    0.1 s); 1/20 (pitch) and 1/40 (roll, yaw) of the paper's allocation gains fly 10 s with tau1
    #    (larger scales or tau2/tau3's extra terms lose the attitude within 1-4 s).
    gain_set: paper
    gain_sets:
      xwing_sim:
        allocation: {differential_axis: 0, rudder_axis: 2, k_pitch: 0.05, k_yaw: 0.0075, k_roll: 0.0125}
