# Open loop at the robot's hover frequency (flight.f_hover of the robot config), zero bias and
# rudder, ground disabled: the robot is free and uncontrolled, so it drifts and tumbles; the run
# checks the simulator end to end (physics, sensors, messages, bag) rather than a flight.
scenario:
  name: hover_open_loop
  robot: default
  duration: 2 s
  seed: 1
  pacing: free
  ground: {enabled: false}
  sensor_noise: true
  start: {position: [0.0, 0.0, 1.5], rpy: [0.0, 0.0, 0.0]}
  commands: {wing_bias_left: 0.0, wing_bias_right: 0.0, rudder: 0.0}
