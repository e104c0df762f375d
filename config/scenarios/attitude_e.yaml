# Attitude task 'e' of config/tasks.yaml (docs/model.md section 5): start at identity 1.5 m up, constant
# hover frequency, position uncontrolled, ground disabled; only the attitude is scored.
scenario:
  name: attitude_e
  robot: default
  duration: 12 s
  seed: 1
  pacing: lockstep
  ground: {enabled: false}
  sensor_noise: true
  start: {position: [0.0, 0.0, 1.5], rpy: [0.0, 0.0, 0.0]}
  task: e
  attitude_controller: tau3
  trajectory_controller: ''
