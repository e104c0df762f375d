# Fixed-body flapping: the torso is held upright at 1.5 m (no ground), wings flap at the hover
# frequency; for the aerodynamic studies and for checking forces without free-flight motion.
scenario:
  name: fixed_body_flapping
  robot: default
  duration: 1 s
  seed: 1
  fixed_body: true
  ground: {enabled: false}
  sensor_noise: false
  start: {position: [0.0, 0.0, 1.5], rpy: [0.0, 0.0, 0.0]}
  commands: {wing_bias_left: 0.0, wing_bias_right: 0.0, rudder: 0.0}
