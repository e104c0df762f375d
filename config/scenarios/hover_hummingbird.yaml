# Position task hover of config/tasks.yaml flown by the tailless two-wing robot
# (config/robots/hummingbird.yaml) with the same control laws as the X-wing: its allocation maps
# roll onto a stroke frequency difference and pitch onto the stroke mean (docs/robots.md).
scenario:
  name: hover_hummingbird
  robot: hummingbird
  duration: 10 s
  seed: 1
  pacing: lockstep
  ground: {enabled: true, end_on_contact: true}
  sensor_noise: true
  start: {position: [0.0, 0.0, 1.5], rpy: [0.0, 0.0, 0.0]}
  task: hover
  attitude_controller: tau3
  trajectory_controller: u_t1
