trim:
  f_hover: 11.688
  frequency_band:
  - 9.688
  - 15.688
  band_below: 2.0
  band_above: 4.0
  weight: 0.264723
  strip_velocity: strip_point
  found_by: flap study trim --robot xwing --strip-velocity strip_point
  date_utc: 2026-12-13T15:11Z
