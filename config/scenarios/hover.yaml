# Position task 'hover' of config/tasks.yaml (docs/model.md section 5), relative to the start point: the
# robot starts hovering upright 1.5 m above the ground (as in the real flights); ground enabled, so
# a crash ends the run with ground_contact.
scenario:
  name: hover
  robot: default
  duration: 10 s
  seed: 1
  pacing: lockstep
  ground: {enabled: true, end_on_contact: true}
  sensor_noise: true
  start: {position: [0.0, 0.0, 1.5], rpy: [0.0, 0.0, 0.0]}
  task: hover
  attitude_controller: tau3
  trajectory_controller: u_t1
