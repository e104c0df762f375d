# Reference tasks of docs/model.md section 5 (read by flap_control.tasks; schema TASK_SCHEMA there).
# Attitude tasks start at the identity attitude and fly at the robot's constant hover frequency with
# position uncontrolled (ground disabled); position tasks are relative to the start point (hovering
# upright 1.5 m above the ground). Angles in rad, rates in rad/s, lengths in m, times in s.
tasks:
  a:
    kind: attitude
    profile: constant_rate
    description: constant roll rate
    omega_d_rad_s: [1.5707963267948966, 0.0, 0.0]
    duration_s: 12.0
  b1:
    kind: attitude
    profile: constant_rate
    description: constant positive pitch rate
    omega_d_rad_s: [0.0, 1.5707963267948966, 0.0]
    duration_s: 12.0
  b2:
    kind: attitude
    profile: constant_rate
    description: constant negative pitch rate
    omega_d_rad_s: [0.0, -1.5707963267948966, 0.0]
    duration_s: 12.0
  c:
    kind: attitude
    profile: constant_rate
    description: constant yaw rate
    omega_d_rad_s: [0.0, 0.0, 1.5707963267948966]
    duration_s: 12.0
  d:
    kind: attitude
    profile: cosine_rate
    description: Omega_d = (pi/2) cos(pi t) [1, 1, 1]
    amplitude_rad_s: 1.5707963267948966
    angular_freq_rad_s: 3.141592653589793
    axis: [1.0, 1.0, 1.0]
    duration_s: 12.0
  e:
    kind: attitude
    profile: euler_steps
    description: steps every 2 s through ZYX Euler (roll, pitch, yaw), Omega_d = 0
    step_period_s: 2.0
    euler_zyx_rad:
      - [1.5707963267948966, 0.0, 0.0]
      - [-1.5707963267948966, 0.0, 0.0]
      - [0.0, 1.5707963267948966, 0.0]
      - [0.0, -1.5707963267948966, 0.0]
      - [0.0, 0.0, -1.5707963267948966]
      - [0.0, 0.0, 1.5707963267948966]
    duration_s: 12.0
  v_circle:
    kind: position
    profile: circle
    description: ventral circle, p_d = (2 - 2 cos 0.2 pi t, 2 sin 0.2 pi t, 0), d_T = [1 0 0]
    radius_m: 2.0
    angular_freq_rad_s: 0.6283185307179586
    d_T: [1.0, 0.0, 0.0]
    duration_s: 20.0
  l_circle:
    kind: position
    profile: circle
    description: lateral circle, same path, d_T = [0 1 0]
    radius_m: 2.0
    angular_freq_rad_s: 0.6283185307179586
    d_T: [0.0, 1.0, 0.0]
    duration_s: 20.0
  lemniscate:
    kind: position
    profile: lemniscate
    description: p_d = (2 - 2 cos(wt)/(1 + sin^2 wt), 2 sin(wt)/(1 + sin^2 wt), 0), w = 0.2 pi
    radius_m: 2.0
    angular_freq_rad_s: 0.6283185307179586
    d_T: [1.0, 0.0, 0.0]
    duration_s: 20.0
  p2p:
    kind: position
    profile: steps
    description: 0 for t <= 2, (2, 2, 2) for 2 < t <= 8, 0 after
    waypoints_m: [[0.0, 0.0, 0.0], [2.0, 2.0, 2.0], [0.0, 0.0, 0.0]]
    switch_times_s: [2.0, 8.0]
    d_T: [1.0, 0.0, 0.0]
    duration_s: 14.0
  hover:
    kind: position
    profile: hover
    description: hold the start point
    d_T: [1.0, 0.0, 0.0]
    duration_s: 10.0
  level:
    kind: attitude
    profile: constant_rate
    description: hold the start attitude (Omega_d = 0); for checks of the attitude loop and its signs
    omega_d_rad_s: [0.0, 0.0, 0.0]
    duration_s: 5.0
