# Workload of `flap bench sweep`: short closed-loop runs of the real embedded runner (the benchmark
# repeats these runs serially and on the pools). Kept short so the benchmark takes about a minute.
sweep:
  name: bench
  seed: 1
  base:
    inline:
      name: bench
      robot: default
      duration: 0.5 s
      task: a
      attitude_controller: tau3
      ground: {enabled: false}
      # Topics the metrics do not read are off: writing them costs more than the physics.
      publish: {aero_elements: 0 Hz, aero_markers: 0 Hz, clock: 0 Hz, joint_states: 0 Hz, induced_velocity: 0 Hz, status: 0 Hz}
  draws: 8
  parameters:
    control.attitude_node.k_R: {distribution: uniform, low: 1.0, high: 3.0}
  metrics: [psi_max, psi_rms]
