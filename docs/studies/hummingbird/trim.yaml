trim:
  f_hover: 29.533
  frequency_band:
  - 27.533
  - 33.533
  band_below: 2.0
  band_above: 4.0
  weight: 0.11772
  strip_velocity: strip_point
  found_by: flap study trim --robot hummingbird --strip-velocity strip_point
  date_utc: 2026-12-13T15:16Z
