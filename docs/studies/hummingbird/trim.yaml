trim:
  f_hover: 32.448
  frequency_band:
  - 30.448
  - 36.448
  band_below: 2.0
  band_above: 4.0
  weight: 0.11772
  strip_velocity: strip_point
  found_by: flap study trim --robot hummingbird --strip-velocity strip_point
  date_utc: 2026-12-18T11:42Z
