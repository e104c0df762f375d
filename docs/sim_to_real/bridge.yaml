# Written by `flap identify flight`: the PWM maps fitted to real flights (docs/sim_to_real.md).
bridge:
  serial:
    port: /dev/ttyUSB0
    protocol: multiprotocol
    tx_rate_hz: 50.0
    max_gap_s: 0.07
    reconnect_period_s: 0.5
    realtime_priority: 10
    multiprotocol:
      protocol: 3
      sub_protocol: 0
      rx_num: 0
      option: 0
      low_power: false
      frame_len: 27
    crsf_address: 200
  channels:
    count: 16
    unused_us: 1500.0
    band_from_robot: ''
    joints:
      rudder:
        channel: 0
        neutral_us: 1689.731
        us_per_unit: 38197.185
        inverted: false
        min_us: 900.0
        max_us: 2100.0
        value_min: -0.7853982
        value_max: 0.7853982
      wing_bias_left:
        channel: 1
        neutral_us: 1488.984
        us_per_unit: 38197.185
        inverted: false
        min_us: 900.0
        max_us: 2100.0
        value_min: -0.7853982
        value_max: 0.7853982
      flap_frequency:
        channel: 2
        neutral_us: 1907.101
        us_per_unit: 50.0
        inverted: true
        min_us: 900.0
        max_us: 2100.0
        value_min: 11.927
        value_max: 17.927
        failsafe_us: 2100.0
      wing_bias_right:
        channel: 3
        neutral_us: 1796.287
        us_per_unit: 38197.185
        inverted: false
        min_us: 900.0
        max_us: 2100.0
        value_min: -0.7853982
        value_max: 0.7853982
  safety:
    command_timeout_s: 0.2
    pose_timeout_s: 0.1
    geofence_min_m:
    - -3.0
    - -3.0
    - 0.0
    geofence_max_m:
    - 3.0
    - 3.0
    - 3.5
    command_abs_max: 1000.0
  mocap:
    source: ros
    topic: /mocap/flapper/pose
    dropout_s: 0.05
    rate_filter_w_n: 188.4956
    rate_filter_zeta: 0.8
    qualisys:
      host: 127.0.0.1
      port: 22223
      body: flapper
      version: '1.25'
      frames: allframes
      reconnect_period_s: 1.0
  status_rate_hz: 2.0
  preflight:
    discovery_s: 1.0
    window_s: 2.0
    mocap_rate_min_hz: 90.0
    pose_max_age_s: 0.05
    quaternion_norm_tol: 0.01
    tx_rate_min_hz: 45.0
    command_rate_min_hz: 50.0
    control_nodes:
    - filter_node
    - eso_node
    - reference_node
    - trajectory_node
    - attitude_node
  calibrate:
    servo_steps_us:
    - 1200.0
    - 1350.0
    - 1500.0
    - 1650.0
    - 1800.0
    motor_steps_us:
    - 1700.0
    - 1600.0
    - 1500.0
    - 1400.0
    - 1300.0
    motor_limit_us: 1300.0
    settle_s: 1.0
    min_points: 3
    max_relative_residual: 0.05
    servo_us_per_unit_range:
    - 100.0
    - 5000.0
    motor_us_per_unit_range:
    - 5.0
    - 500.0
    servo_abs_max_rad: 3.1416
    bridge_wait_s: 3.0
