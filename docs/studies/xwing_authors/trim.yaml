trim:
  f_hover: 10.755
  frequency_band:
  - 8.755
  - 14.755
  band_below: 2.0
  band_above: 4.0
  weight: 0.264723
  strip_velocity: wing_com_plus_offset
  found_by: flap study trim --robot xwing --strip-velocity wing_com_plus_offset
  date_utc: 2026-12-13T15:25Z
