trim:
  f_hover: 14.102
  frequency_band:
  - 12.102
  - 18.102
  band_below: 2.0
  band_above: 4.0
  weight: 0.264723
  strip_velocity: strip_point
  found_by: flap study trim --robot xwing --strip-velocity strip_point
  date_utc: 2026-12-13T15:32Z
