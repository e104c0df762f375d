# Simulator settings shared by sim_node and the embedded runner (flap_sim.scenario.SIM_SCHEMA).
# Scenarios (config/scenarios/*.yaml) may override `publish` rates and turn sensor noise off.
sim:
  sensors:
    # Mocap-like pose (the authors' Qualisys: 100 Hz); noise per sample, per axis.
    mocap: {rate: 100 Hz, latency: 5 ms, position_noise: 0.2 mm, attitude_noise: 0.002 rad}
    # IMU at the robot's imu_site (the filter, ESO and tracker run at 1 kHz, docs/model.md section 1).
    # Noise per sample; bias: initial N(0, sigma), random walk per sqrt(s). Typical MEMS figures.
    imu: {rate: 1000 Hz, latency: 0 ms, gyro_noise: 0.003 rad/s, gyro_bias_sigma: 0.005 rad/s, gyro_bias_walk: 0.0005,
          accel_noise: 0.05 m/s^2, accel_bias_sigma: 0.05 m/s^2, accel_bias_walk: 0.001, orientation_noise: 0.002 rad}
  # Publication rates of the simulator's own topics (sim time). 0 turns a topic off.
  publish:
    # /clock: the ROS nodes' time source (logs, timers under sim time); the control nodes tick on the
    # sensor stamps and take /clock only as the tick's fallback trigger, so one per control tick is
    # enough (each /clock message costs every sim-time node in the graph a callback).
    clock: 100 Hz
    joint_states: 100 Hz
    aero_wrench: 100 Hz          # total + one per surface
    aero_elements: 10 Hz         # PointCloud2 of every strip
    aero_markers: 10 Hz
    induced_velocity: 100 Hz
    ground_truth: 100 Hz
    status: 1 Hz
    tf: 50 Hz                    # /flap/tf: world->base_link (true pose) and every URDF joint's frame
  # A run ends early (failure) when the state leaves these bounds or becomes non-finite.
  end:
    max_speed: 50 m/s
    max_rate: 1000 rad/s
    max_distance: 1000 m
  # A scenario whose start state is beyond these is refused (flap_sim.scenario.check_start_state):
  # MuJoCo resets a state it cannot integrate (a huge qacc; measured on the X-wing: a start at 500 m/s
  # or 5000 rad/s is reset in the first step, 200 m/s or 2000 rad/s is not). Between the `end` bounds
  # and these a run starts and ends as a runaway at its first step.
  start_limits:
    max_position: 1000 m        # |start.position|
    max_speed: 100 m/s          # |start.velocity|
    max_rate: 2000 rad/s        # |start.angular_velocity|
  # Fixed-body mode: the root is moved kinematically along the scenario's start pose and velocity;
  # this armature (kg on the translations, kg m^2 on the rotations) makes the flapping parts see a
  # base that does not yield to their reactions within a step.
  fixed_body_armature: 1000.0
  # Arrow length per newton of force on /flap/aero/markers.
  marker_scale: 0.5             # m of arrow per N
  # /flap/aero/markers: false = one arrow per surface (at its force-weighted centre of pressure),
  # true = one segment per strip (400 points per message: slow in Python, ~2 ms each).
  marker_per_strip: false
  # sim_node: a graph's wait_for_subscribers wait on /flap/sim/status is there for the recorder; while
  # no node named 'recorder' is in the graph, it ends after this long.
  node:
    status_wait: 1 s
    # realtime pacing: a warning (at most once a second) while the simulation is more than this far
    # behind the wall clock, i.e. the machine does not give the graph the CPU it needs; 0 = never.
    lag_warning: 0.1 s
    # SCHED_FIFO priority of sim_node in realtime pacing (0 = normal scheduling). Lockstep and free
    # pacing run at normal priority: in the paced HIL graph a real-time simulator outran the RC
    # receiver that paces it (Psi RMS 0.09-0.12 against 0.02-0.04). Below bridge_node's (bridge.yaml
    # serial.realtime_priority 10); the control nodes take control.yaml scheduling.realtime_priority.
    realtime_priority: 5
