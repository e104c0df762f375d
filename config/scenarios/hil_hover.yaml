# The HIL graph's scenario (config/graphs/hil.yaml): hover_open_loop's start (upright at 1.5 m, free,
# ground off, sensor noise on) with the simulator publishing only what hardware in the loop uses.
# Why: on a 2-core machine the ten HIL processes plus the recorder cannot keep up with the default
# rates (/clock at 1 kHz reaches every use_sim_time node: 10 processes x 1000 callbacks/s; the aero
# wrench, per-surface wrenches, strips, markers, induced velocity and joint states would be published
# and recorded but read by no HIL node). At those rates the sim runs behind wall time in catch-up
# bursts and the controllers lag it by 0.3-0.9 s of sim time. /clock at 200 Hz still
# lands on every 10 ms control boundary (reference_node's tick trigger).
scenario:
  name: hil
  robot: default
  duration: 5 s
  seed: 1
  pacing: realtime
  ground: {enabled: false}
  sensor_noise: true
  start: {position: [0.0, 0.0, 1.5], rpy: [0.0, 0.0, 0.0]}
  commands: {wing_bias_left: 0.0, wing_bias_right: 0.0, rudder: 0.0}
  publish: {clock: 200 Hz, aero_wrench: 0 Hz, aero_elements: 0 Hz, aero_markers: 0 Hz, induced_velocity: 0 Hz,
            joint_states: 0 Hz, tf: 0 Hz}   # tf: the bridge sends world->base_link from mocap, as in flight
