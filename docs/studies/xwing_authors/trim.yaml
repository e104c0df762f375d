trim:
  f_hover: 9.674
  frequency_band:
  - 7.674
  - 13.674
  band_below: 2.0
  band_above: 4.0
  weight: 0.264723
  strip_velocity: wing_com_plus_offset
  found_by: flap study trim --robot xwing --strip-velocity wing_com_plus_offset
  date_utc: 2026-12-18T11:33Z
