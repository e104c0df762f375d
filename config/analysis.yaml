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
    # A gap longer than drop_factor x the topic's median gap counts as drops: round(gap/median) - 1 messages.
    drop_factor: 1.5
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
