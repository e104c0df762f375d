# Identification: `flap predict`, `flap identify flight` (sim-to-real, docs/sim_to_real.md) and `flap identify attitude`
# Read by flap_tools.identify.settings (schema there). Units as written.
identify:
  data:
    max_gap_s: 0.1 s               # a gap between distinct mocap samples longer than this splits a segment
    rate_smoothing_samples: 5      # centred moving average (distinct samples) after the SO(3) central difference
  predict:
    horizons: [0.1, 0.25, 0.5]     # s: prediction horizons tabulated
    horizon: 0.25 s                # the horizon of the top-level JSON figures (--horizon)
    window_spacing: 0.1 s          # a window starts at every logged state this far apart
    warmup: 0.5 s                  # flapping at f_hover before the snapshot the windows start from
  fit:
    thrust_frequencies: [0.7, 0.85, 1.0, 1.15, 1.3, 1.45, 1.6, 1.75]   # x f_hover: the simulator's thrust table
    moment_step: 0.15              # rad: command step used for the simulator's moment sensitivities
    sensitivity_cycles: 3          # wingbeats averaged per sensitivity measurement
    delays: [0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.12]   # s: candidate command delays (grid)
    accel_smoothing_samples: 9     # moving average (distinct samples) of the accelerations fitted
    bootstrap: 200                 # bootstrap resamples over 1 s blocks
    block: 1.0 s                   # bootstrap block length
    min_gain: 0.02                 # smallest channel gain (real / simulated authority) written to bridge.yaml
    fit_fraction: 1.0              # fraction of each fit flight's airborne time used (1: all of it)
  attitude:
    # `flap identify attitude` (flap_tools.identify.attitude, docs/control_tuning.md): free flight, the
    # hover task held by the configured controllers (config/control.yaml). A sum of sines (Schroeder
    # phases) is added to each actuator channel after the allocation: common wing bias (pitch),
    # half-differential wing bias and rudder. The frequencies lie on the DFT grid of the measured span
    # (an integer number of periods each) and are dealt round-robin to the channels, so one flight
    # measures all three (a channel's frequencies carry no other channel's input).
    duration_s: 20.0               # s, whole flight
    settle_s: 2.0                  # s, before the injection starts (the hover settles)
    f_min_hz: 0.5                  # Hz, lowest injected frequency
    f_max_hz: 16.0                 # Hz, highest injected frequency
    n_frequencies: 21              # 1, on a log grid from f_min to f_max (rounded to the DFT grid)
    amplitude_rad: 0.04            # rad, each sine's amplitude on each channel
    seed: 1                        # 1, simulator seed (sensor noise)
