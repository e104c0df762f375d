# flap_bridge: the real-robot bridge (mocap in, RC channels out over serial, failsafes).
# Read by flap_bridge.config (schema-checked). Units as declared there; "<number> <unit>" works too.
bridge:
  serial:
    port: /dev/ttyUSB0            # the DIY Multiprotocol TX module (USB serial adapter)
    protocol: multiprotocol       # multiprotocol | sbus | crsf
    tx_rate_hz: 50.0              # frames per second (the module drops the link after 70 ms without one)
    max_gap_s: 0.070              # the module's own signal-loss limit; the TX loop warns on a longer gap
    reconnect_period_s: 0.5       # retry opening the port this often after an error or an unplug
    # SCHED_FIFO priority for every thread of bridge_node (0 = off): on a loaded machine the fair
    # scheduler left the whole process waiting 100-400 ms for a CPU (HIL, 10 processes on 2 cores).
    # The whole process, not the TX thread alone: that one would then wait for the interpreter lock
    # held by a descheduled thread. Needs CAP_SYS_NICE or an rtprio limit (limits.conf
    # `@realtime - rtprio 20`); without it the node warns and runs at normal priority.
    realtime_priority: 10
    multiprotocol:
      protocol: 3                 # FrSky D (the authors' receiver)
      sub_protocol: 0
      rx_num: 0
      option: 0
      low_power: false
      frame_len: 27
    crsf_address: 200             # 0xC8, flight controller

  # Channel map: joint name -> RC channel (0-based). us = neutral_us + s * us_per_unit * value with
  # s = -1 when inverted, +1 otherwise; clamped to [min_us, max_us]; value first limited to
  # [value_min, value_max] (joint units). failsafe_us: what the channel sends when not armed.
  # The authors' map (docs/model.md section 6): 0 rudder, 1 left wing bias, 2 flapping motor (inverted:
  # 900 us = full, 2100 us = stop), 3 right wing bias; PWM limits [900, 2100] us.
  channels:
    count: 16
    unused_us: 1500.0             # channels no joint uses
    band_from_robot: default      # flap_frequency limited to this robot's flight.frequency_band ('' = value_min/max)
    joints:
      rudder:
        channel: 0
        neutral_us: 1500.0
        us_per_unit: 763.9437     # us/rad: +-pi/4 spans the PWM limits 900..2100 us
        inverted: false
        min_us: 900.0
        max_us: 2100.0
        value_min: -0.7853982     # rad (docs/model.md section 1: rudder range +-pi/4)
        value_max: 0.7853982
      wing_bias_left:
        channel: 1
        neutral_us: 1500.0
        us_per_unit: 763.9437     # us/rad
        inverted: false
        min_us: 900.0
        max_us: 2100.0
        value_min: -0.7853982     # rad (bias range +-pi/4)
        value_max: 0.7853982
      flap_frequency:
        # Frequency -> throttle: linear from 0 Hz = stop (2100 us) to full throttle (900 us) at
        # f_full_hz = 1200 us / us_per_unit. Default 50 us/Hz: f_full_hz = 24 Hz, above the top of
        # the robot's band (robot config flight.frequency_band); a real robot replaces it with its measured frequency-vs-throttle
        # calibration. Commanded frequencies are limited to the robot's controller band
        # (band_from_robot; value_min/value_max when that is ''): below the band (negative included)
        # the motor stop (failsafe_us) is sent, above it the command is rejected and the bridge goes
        # to failsafe; never a throttle outside the band. failsafe_us must be the stop (0 Hz): a
        # config whose failsafe or disarmed pulse is a throttle, or without this joint, is refused.
        channel: 2
        neutral_us: 2100.0
        us_per_unit: 50.0         # us/Hz
        inverted: true
        min_us: 900.0
        max_us: 2100.0
        value_min: 17.0           # Hz, used only when band_from_robot is ''
        value_max: 23.0
        failsafe_us: 2100.0       # motor stop
      wing_bias_right:
        channel: 3
        neutral_us: 1500.0
        us_per_unit: 763.9437     # us/rad
        inverted: false
        min_us: 900.0
        max_us: 2100.0
        value_min: -0.7853982
        value_max: 0.7853982

  safety:
    command_timeout_s: 0.2        # no /flap/actuators/command for this long -> failsafe
    pose_timeout_s: 0.1           # no mocap pose for this long -> failsafe (10 frames at 100 Hz)
    geofence_min_m: [-3.0, -3.0, 0.0]    # world ENU box the robot must stay in
    geofence_max_m: [3.0, 3.0, 3.5]
    # A joint value with |value| above this (joint units: rad, Hz) is treated like NaN: rejected, so
    # that joint's command goes stale (failsafe after command_timeout_s). Every joint the channel map
    # drives must be fresh (stamp advancing, within command_timeout_s) and finite while armed.
    command_abs_max: 1000.0

  mocap:
    source: ros                   # ros (PoseStamped topic) | qualisys (qtm-rt client)
    topic: /mocap/flapper/pose    # vrpn_mocap style: /vrpn_mocap/<body>/pose
    dropout_s: 0.05               # a gap longer than this between frames counts as a dropout
    rate_filter_w_n: 188.4956     # rad/s (2 pi 30 Hz): light low-pass on the finite-difference rate
    rate_filter_zeta: 0.8
    qualisys:
      host: 127.0.0.1
      port: 22223                 # QTM RT little-endian port
      body: flapper               # 6DOF body name in QTM
      version: '1.25'             # RT protocol version
      frames: allframes           # allframes | frequency:N | frequencydivisor:N
      reconnect_period_s: 1.0

  status_rate_hz: 2.0             # /flap/bridge/status

  # flap preflight: go/no-go checks over DDS before arming (flap_bridge/preflight.py). The mocap
  # gap limit is safety.pose_timeout_s, the geofence safety.geofence_*_m.
  preflight:
    discovery_s: 1.0              # wait this long for DDS discovery before measuring
    window_s: 2.0                 # then measure the mocap, bridge status and control status topics this long
    mocap_rate_min_hz: 90.0       # the mocap pose topic's rate (a 100 Hz system)
    pose_max_age_s: 0.05          # newest pose: |receipt time - its own stamp| (clocks in sync, stream live)
    quaternion_norm_tol: 0.01     # | |q| - 1 | of every pose
    tx_rate_min_hz: 45.0          # the bridge's measured TX frame rate (serial.tx_rate_hz 50)
    command_rate_min_hz: 50.0     # the control nodes' commands as the bridge receives them
    control_nodes: [filter_node, eso_node, reference_node, trajectory_node, attitude_node]

  # flap calibrate CHANNEL: pulse steps and the fit's limits (flap_bridge/calibrate.py).
  calibrate:
    servo_steps_us: [1200.0, 1350.0, 1500.0, 1650.0, 1800.0]
    # inverted motor: lower pulse = more throttle; every step between the stop and motor_limit_us
    motor_steps_us: [1700.0, 1600.0, 1500.0, 1400.0, 1300.0]
    motor_limit_us: 1300.0        # the motor is never stepped further from its stop than this pulse
    settle_s: 1.0                 # each step is held this long before the response is asked for
    min_points: 3                 # distinct pulses needed for a fit
    max_relative_residual: 0.05   # RMS residual / measured span above this: refused (not a line)
    servo_us_per_unit_range: [100.0, 5000.0]   # us/rad; outside: refused (e.g. degrees given as rad)
    motor_us_per_unit_range: [5.0, 500.0]      # us/Hz
    servo_abs_max_rad: 3.1416     # a measured servo angle beyond this is absurd (pi)
    bridge_wait_s: 3.0            # listen this long for a bridge status (a bridge holds the port)
