# Analysis of logs (`flap analyze`, `flap import`, `flap replay`, `flap render`).
# Every number with a unit; read through flap_tools.analysis.settings (schema with units and ranges).
analysis:
  steady_state:
    # Automatic steady-state window (docs/model.md section 5: metrics "over the steady-state window").
    # Rule: over the scored span [a, b] (whole log, or the longest airborne segment of a real flight),
    # compute the moving RMS of the error (Psi, or |e_p| for position tasks) over `rms_window_s`.
    # The window starts at the first time t_s >= a + min_settle_s at which that moving RMS stays at or
    # below `band_factor` x (its median over the second half of the span) for `hold_s`; it never starts
    # later than a + max_settle_fraction (b - a). It ends at b - trim_end_s.
    rms_window_s: 1.0
    band_factor: 2.0
    hold_s: 1.0
    min_settle_s: 1.0
    max_settle_fraction: 0.5
    trim_end_s: 0.0
  rates:
    # Message rates and gaps are measured on each message's sample time: its header stamp, for /clock its
    # clock field, for a MarkerArray its first marker's stamp, for rcl_interfaces/Log its stamp (the log
    # time only for a topic with none of these). Messages that share a stamp count once (several
    # publishers: the attitude and the reference/trajectory node each send /flap/actuators/command per tick).
    # A gap longer than missing_factor expected periods counts round(gap / period) - 1 missing messages.
    missing_factor: 1.5
    # Where each periodic topic's expected rate is set, for simulator runs (run metadata source
    # 'simulation'): sim.<key>... of config/sim.yaml with the scenario's publish overrides (a rate in Hz),
    # control.<node>.<key> of config/control.yaml with the run's parameter overrides (a period in s;
    # 'A or B': B where A is 0, e.g. a filter that publishes every IMU sample). Patterns as in fnmatch.
    # Other topics, and every topic of a flight log or of a bag without run metadata, are measured
    # against their median stamp gap.
    expected:
      /clock: sim.publish.clock
      /flap/pose: sim.sensors.mocap.rate
      /flap/imu: sim.sensors.imu.rate
      /flap/imu/filtered: control.filter_node.publish_period_s or sim.sensors.imu.rate
      /flap/joint_states: sim.publish.joint_states
      /flap/aero/wrench: sim.publish.aero_wrench
      /flap/aero/wrench/*: sim.publish.aero_wrench
      /flap/aero/elements: sim.publish.aero_elements
      /flap/aero/markers: sim.publish.aero_markers
      /flap/induced_velocity: sim.publish.induced_velocity
      /flap/ground_truth/odom: sim.publish.ground_truth
      /flap/odom: control.eso_node.publish_period_s or sim.sensors.mocap.rate
      /flap/eso/disturbance: control.eso_node.publish_period_s or sim.sensors.mocap.rate
      /flap/setpoint/position: control.reference_node.control_period_s
      /flap/setpoint/attitude: control.reference_node.control_period_s
      /flap/control/thrust: control.trajectory_node.control_period_s
      /flap/control/torque: control.attitude_node.control_period_s
      /flap/actuators/command: control.attitude_node.control_period_s
    # Topics that carry events, not a rate (status and diagnostics, logs, commands a person sends):
    # reported as a count with the diagnostic levels seen.
    events: ['/flap/sim/status', '/flap/control/status', '/flap/bridge/status', '/flap/bridge/arm',
             '/flap/study/cases', '/rosout', '/parameter_events', '/diagnostics']
    # Topics that carry several messages per sample time by design (one TransformStamped per frame):
    # their rate counts stamps, and messages sharing a stamp are not duplicates.
    several_per_stamp: ['/flap/tf']
  saturation:
    # A command counts as saturated within this fraction of its range from a limit.
    tolerance_fraction: 0.01
  airborne:
    # Real flights: airborne while the altitude is above min_altitude_m and the motor channel is not at
    # stop (farther than motor_stop_margin_us from the stop pulse); segments shorter than min_duration_s
    # are dropped, gaps shorter than merge_gap_s are bridged. The last fall_trim_s of each segment (the
    # fall that ends it: the motor is cut only after the crash) are left out.
    min_altitude_m: 0.3
    motor_stop_margin_us: 50.0
    min_duration_s: 2.0
    merge_gap_s: 0.2
    fall_trim_s: 0.5
  import:
    # Rotation matrices in the authors' logs that are farther than this from SO(3) (|det R - 1| or
    # ||R^T R - I||_F) are projected to the nearest rotation (SVD) and counted as invalid in the report.
    rotation_tolerance: 0.05
  plots:
    # Instants at which the spanwise force distribution is drawn: fractions of the stroke cycle of the
    # stroke-cycle plot (the whole cycle of element messages nearest the window's middle), else of the window.
    span_instants_fraction: [0.25, 0.5, 0.75]
    dpi: 110
  render:
    width_px: 480
    height_px: 360
    fps: 10.0
    duration_max_s: 10.0
    snapshots: 4
    # Length of a force arrow per newton of strip force.
    arrow_m_per_n: 5.0         # m/N: a 10 mN strip force draws a 5 cm arrow
    arrow_width_m: 0.0015
    headlight_ambient: 0.35   # grey level of the camera headlight (0..1)
    headlight_diffuse: 0.75
