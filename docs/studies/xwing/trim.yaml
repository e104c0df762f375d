trim:
  f_hover: 13.927
  frequency_band:
  - 11.927
  - 17.927
  band_below: 2.0
  band_above: 4.0
  weight: 0.264723
  strip_velocity: strip_point
  found_by: flap study trim --robot xwing --strip-velocity strip_point
  date_utc: 2026-12-18T11:19Z
