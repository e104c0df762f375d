# Flight-control gains and limits (docs/model.md section 4; the paper's values), in the ROS
# `node: {ros__parameters: ...}` shape. Read by flap_control.params (schemas with units and ranges)
# for the nodes and for the embedded ControlStack alike. Robot properties (mass, f_hover, frequency
# band) are NOT here: they come from the robot's config (trim study).
# Inputs every control node accepts (flap_control.limits, checked where messages become records):
# a message with a non-finite value, or a magnitude beyond these bounds, is not a measurement. It is
# dropped like a NaN (the last good value stays), counted and reported on /flap/control/status.
# The bounds are far outside flight (the simulated X-wing: |p| < 4 m, |omega| < 13 rad/s, IMU specific
# force < 600 m/s^2 from the flapping) and well inside what the algorithms compute without overflow.
input_limits:
  position_m: 1000.0                # m, each component of a position (pose, odometry, setpoint)
  velocity_m_s: 100.0               # m/s, each component of a velocity (odometry, setpoint)
  acceleration_m_s2: 10000.0        # m/s^2, IMU specific force, thrust u_t, setpoint acceleration
  angular_velocity_rad_s: 1000.0    # rad/s, IMU rates, setpoint Omega_d
  angular_acceleration_rad_s2: 100000.0   # rad/s^2, setpoint Omega_d_dot
  force_n: 100.0                    # N, ESO disturbance
  quaternion_norm_tolerance: 0.01   # 1, | |q| - 1 | of an orientation (an IMU's all-zero one: none given)
# Scheduling of every control node process (and of the composed control_node): SCHED_FIFO at this
# priority where the system permits it (flap_msgs_py.realtime; 0 = normal scheduling). Below
# bridge_node's (bridge.yaml serial.realtime_priority 10), equal to sim_node's (sim.yaml).
scheduling:
  realtime_priority: 5
filter_node:
  ros__parameters:
    w_n: 50.26548245743669          # rad/s, 2 pi 8 (docs/model.md 4.1)
    zeta: 0.8                       # 1
    max_gap_s: 0.1                  # s, longer IMU gap restarts the filter
    publish_period_s: 0.01          # s, publish filtered rates once per control tick (0: every sample)
    input_timeout_s: 0.1            # s, unused by the filter (kept for the common guard)
eso_node:
  ros__parameters:
    G_p: [20.0, 20.0, 20.0]         # docs/model.md 4.4
    G_v: [10.0, 10.0, 10.0]
    G_z: [5.0, 5.0, 5.0]
    rho_e: 0.5
    max_gap_s: 0.2                  # s, longer pose gap restarts the observer
    max_dt_s: 0.02                  # s, longest interval integrated (a longer one is clipped)
    step_s: 0.001                   # s, internal Euler step: 1 kHz (docs/model.md 4.4) even on 100 Hz mocap
    publish_period_s: 0.01          # s, publish odom/disturbance once per control tick (0: every sample)
    input_timeout_s: 0.1            # s, thrust command older than this -> observer uses hover thrust
reference_node:
  ros__parameters:
    task: hover                     # name in config/tasks.yaml
    control_period_s: 0.01          # s, control tick (docs/model.md section 1: controller 10 ms)
    start_delay_s: 0.0              # s, task clock starts this long after the first pose
    input_timeout_s: 0.1            # s, pose older than this at a tick -> reported
    # A tick triggered (IMU, /clock) before the pose due by then is held until that pose arrives, so
    # it names the same pose over DDS as in the embedded stack (flap_control.units.ReferenceUnit).
    wait_for_due_pose: true
    pose_period_samples: 8          # 1, intervals/latencies behind the pose period and latency medians
    pose_overdue_periods: 1.0       # 1 (pose periods), a pose later than this past its due time is not waited for
    pose_wait_wall_s: 0.05          # s (wall), reference_node: a held tick computes without its pose after this
trajectory_node:
  ros__parameters:
    controller: u_t1                # u_t1 | u_t2 | u_t3 (docs/model.md 4.5)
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
      feedforward: true             # add v_d_dot + g e3 (the printed u_t2 has none and cannot hover, docs/model.md 4.5)
    u_t3:
      K_s3: [0.5, 0.5, 0.5]
      K_v3: [0.5, 0.5, 0.5]
      K_ep3: [8.0, 8.0, 8.0]
      K_ev3: [0.5, 0.5, 0.5]
    desired_attitude:
      eps_k: 1.0e-9                 # 1, regulariser of the tilt formula (docs/model.md 4.6)
      u_min_m_s2: 1.0e-3            # m/s^2, below: keep the last tilt
      v_min_m_s: 1.0e-3             # m/s, below: keep the last heading
    tracker:
      K_wf: 8.0                     # 1/s (docs/model.md 4.6)
      k_Rf: 120.0                   # 1/s^2
      G_f: [1.0, 1.0, 1.0]
      dt_s: 0.001                   # s, 1 kHz
    g_m_s2: 9.81
    frequency_max_hz: 0.0           # Hz, controller's top frequency; 0 = the robot's band top (trim study)
    # Gain sets (flap_control.params.resolve_gain_set): `gain_set: NAME` applies `gain_sets.NAME`
    # (only the keys it changes) on top of the paper's values above ('paper'). The trajectory laws fly
    # the simulated X-wing with the paper's gains, so this node has no other set; the default set of
    # attitude_node ('xwing_sim') changes only its allocation.
    gain_set: paper
attitude_node:
  ros__parameters:
    controller: tau3                # tau1 | tau2 | tau3 (docs/model.md 4.3)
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
    # tau2 projection (not in the paper; docs/model.md 4.3, flap_control/attitude.py): after each step
    # Jbar's eigenvalues are clipped to [J_min, J_max]. Without it the law drives Jbar indefinite (negative eigenvalue
    # after 0.3 s) and to 0.7..4.6 kg m^2, the term Omega x Jbar Omega reaches |tau| ~ 400 and the
    # robot falls. J_min ~ 1/10 of the body's smallest principal inertia (9.3e-6, robot.yaml) keeps it
    # positive definite; J_max = 10 J0 (~50x the largest, 2.0e-5) bounds |Omega x Jbar Omega| to 0.1 at
    # 10 rad/s. Hover (u_t2, seeds 1-3) flies 10 s with these.
    J_min: 1.0e-6                   # kg m^2, smallest eigenvalue of Jbar
    J_max: 1.0e-3                   # kg m^2, largest eigenvalue of Jbar
    k_v: 0.15
    rho_v: 0.5
    # Not in the paper (flap_control/attitude.py module docstring; zero / 'paper' = the paper's laws):
    phi_v: 0.0                      # rad/s, tau3 boundary layer of sgn(e_A)|e_A|^rho_v
    error_form: paper               # paper | half_angle (2 e_R / sqrt(1 + tr(R_d^T R))) | monotonic (e_R up to pi/2, then 2 - sin(theta)): no critical point at pi
    k_ff: [0.0, 0.0, 0.0]           # N m per rad/s, desired body-rate feed-forward
    k_ffa: [0.0, 0.0, 0.0]          # N m per rad/s^2, desired body-acceleration feed-forward
    ff_cutoff_hz: [0.0, 0.0, 0.0]   # Hz, per-axis first-order low-pass of the feed-forward torque (0: none)
    # The allocation (torque -> actuator commands) is the robot's: the `allocation:` block of its
    # config (config/robot.yaml, config/robots/<name>.yaml; flap_control.allocation). Here: changes of
    # its channels per robot name, {ROBOT: {CHANNEL: {gain, limit}}} (the base: none, the robot's own).
    allocation: {}
    # A user attitude controller (flap_control.plugin.Controller, docs/plugin_controllers.md) replacing
    # `controller`: its factory by dotted name ('package.module:factory') and the factory's keyword
    # arguments (its gains, SI units). '' = the built-in law above.
    plugin: ''
    plugin_params: {}
    # Gain sets: the values above are the paper's ('paper', docs/model.md 4.3 and 4.7; the X-wing's
    # allocation in config/robot.yaml is the paper's). The default 'xwing_sim' keeps every controller
    # gain and the paper's axes and limits, and scales the X-wing's pitch and yaw allocation gains down
    # (k_pitch 1 -> 0.25, k_yaw 0.3 -> 0.05; roll -0.5 kept; other robots keep their own). Why, measured
    # on the simulated X-wing (docs/control_tuning.md): with the paper's gains the wing
    # biases run a limit cycle, bang-bang between about +-0.79 rad at 5-7 Hz (tau1 + u_t2 hover:
    # bias std 0.57 rad, 93 % of its power at 3-10 Hz): the loop gain is too high for this plant and
    # only the bias limits and the servo slew (pi/3 per 0.1 s) bound the oscillation (with a 10x faster
    # servo the paper set loses the robot in 1.4 s). tau1 + u_t2 still hovers through the limit cycle,
    # tau3 + u_t1 and tau1 + u_t1 do not (lost after 3.8-4.4 s). With this set the bias std falls to
    # 0.03-0.07 rad and tau3 + u_t1 hover (|e_p| RMS 0.009 m after 4 s, seeds 1-3) and fly the 30 s
    # ventral circle (|e_p| RMS 0.17 m). Grid behind the choice (tau3 + u_t1, seeds 1-2, k_roll -0.5):
    # k_pitch 0.2..0.3 fly the circle, 0.12 and 0.4 lose it. k_yaw trades the yaw task against the
    # rest: task c (yaw at pi/2 rad/s) with tau3 has Psi RMS 1.22 / 0.37 / 0.15 / 0.10 at k_yaw 0.05 /
    # 0.1 / 0.2 / 0.3, but the circle's |e_p| RMS grows 0.17 / 0.18 / 0.25 m (at 0.3 one seed of two is
    # lost), and in `flap bench control` k_yaw 0.1 also loses b1 with tau3 (Psi RMS 0.14 -> 0.53, MAX
    # 2) and the point-to-point task with u_t1 (ground contact at 9.7 s). So 0.05.
    # Select the paper's with gain_set: paper.
    # Additions of 'xwing_sim' on top of the paper's law, chosen from `flap identify attitude` (measured
    # plant: docs/control_tuning.md): desired-rate and -acceleration feed-forward k_ff/k_ffa (pitch
    # Y, yaw Z: 1 / (plant gain x allocation gain), times the plant's lag for k_ffa), tau3's
    # boundary layer phi_v with a wider eps (less small-signal gain in the pitch loop, where the 5-7 Hz
    # bias cycle lives) and the 'half_angle' error (no critical point at the 180 deg reversal of task e).
    gain_set: xwing_sim
    gain_sets:
      xwing_sim:
        allocation: {xwing: {pitch: {gain: 0.25}, yaw: {gain: 0.05}}}
        eps: 0.4
        phi_v: 1.0
        error_form: half_angle
        k_ff: [0.0, 0.36, 2.5]
        k_ffa: [0.0, 0.005, 0.03]
        ff_cutoff_hz: [0.0, 2.0, 0.0]
