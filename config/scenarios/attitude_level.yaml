# Attitude task 'level' of config/tasks.yaml (docs/model.md section 5): start at identity 1.5 m up, constant
# hover frequency, position uncontrolled, ground disabled; only the attitude is scored.
scenario:
  name: attitude_level
  robot: default
  duration: 5 s
  seed: 1
  pacing: lockstep
  ground: {enabled: false}
  sensor_noise: true
  start: {position: [0.0, 0.0, 1.5], rpy: [0.0, 0.0, 0.0]}
  task: level
  attitude_controller: tau3
  trajectory_controller: ''
