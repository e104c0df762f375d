# Aerodynamic studies (`flap study NAME`): which cases, how long to settle, how many cycles to average.
# Read through flap_sim.studies.params.SCHEMA (types, units, ranges). Angles accept "22.5 deg".
# Every case runs the robot with its body held fixed (the simulator's fixed-body mode) at the
# study pose, lets the passive pitch and the wake settle, then averages over whole flapping cycles.
studies:
  robot: xwing                     # robot name (config/robots/<name>.yaml) or path
  strip_velocity: strip_point      # strip_point (default, physically right) | wing_com_plus_offset (authors' convention)
  settle_cycles: 6                 # 1: whole flapping cycles discarded before averaging
  settle_min_s: 0.6                # s: and at least this long (the wake delay needs its history)
  average_cycles: 6                # 1: whole cycles averaged
  record_cycles: 2                 # 1: last cycles of each case written to the study's MCAP
  # Wake delay (docs/model.md section 3): config/aero.yaml's 1 s history holds delays down to ~5.5 Hz
  # (the X-wing's delay is 1.10 s at 5 Hz, the sweeps' lowest frequency), so each case keeps a longer
  # one, and settling goes on (whole cycles) until the wake has reached the tails.
  wake_history_s: 3.0              # s: each case's wake history (the longer of this and aero.yaml's)
  wake_settle_cycles: 1            # 1: cycles the wake must have reached the tails before averaging
  # Frequency sweeps: the paper's band and the robot's own band (f_hover - 2 .. f_hover + 4 Hz).
  sweep_min_hz: 5.0                # Hz: paper's sweeps start at 5 Hz
  sweep_max_hz: 19.0               # Hz: paper's sweeps end at 19 Hz; extended to cover the robot's band
  passive_rotation:
    # The paper's cases (k = 0.025 N m/rad): 10 Hz, 15 Hz, 15 Hz with a 3 m/s side wind (world +Y,
    # in the stroke plane: the stroke axis is world Z); the same are repeated at the robot's hover
    # frequency when `at_hover` is true. paper_pitch_max / _min: the paper's pitch extremes, printed
    # beside ours (pitch minus bias of the left upper wing, pitch_LU).
    spring_stiffness: 0.025        # N m/rad: the paper's k; the study checks the robot carries it
    cases:
      - {freq_hz: 10.0, wind_mps: [0.0, 0.0, 0.0]}
      - {freq_hz: 15.0, wind_mps: [0.0, 0.0, 0.0]}
      - {freq_hz: 15.0, wind_mps: [0.0, 3.0, 0.0], paper_pitch_max: 0.776 rad, paper_pitch_min: -0.492 rad}
    at_hover: true
    cycles_shown: 3                # 1: cycles plotted per case
  wing_forces:
    # The paper's per-wing force time series (translational, rotational, added mass) in the same
    # cases as passive_rotation; paper_*: the paper's figures, printed beside ours.
    cases:
      - {freq_hz: 10.0, wind_mps: [0.0, 0.0, 0.0], paper_added_mass_peak: 0.08 N}
      - {freq_hz: 15.0, wind_mps: [0.0, 0.0, 0.0]}
      - {freq_hz: 15.0, wind_mps: [0.0, 3.0, 0.0]}
    paper_stopper_fraction_min: 0.25   # 1: the paper's wings sit at the stopper > 25 % of the period
    cycles_shown: 2                # 1: cycles in the CSV and the plot per case
  induced_delay:
    freq_step_hz: 1.0              # Hz
    paper_delay_exponent: 2.0      # 1: the paper plots the delay against 1/f^2 (T_d ~ f^-2)
  averaged_wrench:
    freq_step_hz: 2.0              # Hz
    pitch_commands: ["-22.5 deg", 0.0, "22.5 deg"]   # rad: pi/8 steps (docs/model.md 4.7 cases a..i)
    yaw_commands: ["-22.5 deg", 0.0, "22.5 deg"]     # rad
  rudder_wrench:
    freq_step_hz: 2.0              # Hz
    roll_commands: ["-67.5 deg", "-45 deg", "-22.5 deg", 0.0, "22.5 deg", "45 deg", "67.5 deg"]  # rad
  free_flow:
    freq_step_hz: 2.0              # Hz
    speed: 1.0                     # m/s: free flow (wind) along +-X and +-Y of the body
    directions: ["+X", "-X", "+Y", "-Y"]
  substeps:
    # `flap study substeps` (flap_sim/studies/substeps.py): what limits the MuJoCo step, and convergence.
    linearisation:                 # hinge-moment derivatives of each blade-element term, held body
      freqs_hz: [10.0, 14.0, 19.0]
      settle_s: 0.2 s              # then one cycle sampled every step
      step_ms: 1.0                 # ms: the h of D h / I (one MuJoCo step per 1 ms simulator step)
      joint: pitch_LU
      surface: wing_LU
      eps_rate: 1.0e-3             # rad/s: central difference of the pitch rate
      eps_acc: 1.0                 # rad/s^2: central difference of the pitch acceleration
    convergence:                   # held and free body at f_hover
      counts: [1, 2, 4, 8, 32, 64] # MuJoCo substeps per 1 ms step
      settle_s: 0.6 s
      cycles: 6                    # whole cycles averaged (held)
      free_cycles: [2, 8]          # free body from rest: cycles averaged
      no_aero_rho: 1.0e-9 kg/m^3   # 'no_aero' case: air density (aerodynamics off)
      soft_stop_timeconst_s: 10 ms # 'soft_stopper' case: the stoppers' solref time constant
  trim:
    freq_min_hz: 5.0               # Hz: thrust-vs-weight report from 5 ...
    freq_max_hz: 25.0              # Hz: ... to 25 Hz
    freq_step_hz: 1.0              # Hz
    search_max_hz: 60.0            # Hz: if thrust stays below the weight, the grid extends up to here
    band_below_hz: 2.0             # Hz: controller band = f_hover - band_below ...
    band_above_hz: 4.0             # Hz: ... f_hover + band_above (docs/model.md section 1)
