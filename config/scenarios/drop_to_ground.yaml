# No flapping, ground enabled: the robot falls from 0.3 m and the run ends with ground_contact.
scenario:
  name: drop_to_ground
  robot: default
  duration: 2 s
  seed: 1
  ground: {enabled: true, end_on_contact: true}
  start: {position: [0.0, 0.0, 0.3], flapping: false}
  commands: {flap_frequency: 0.0}
