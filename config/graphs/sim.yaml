# The simulator alone (plus the recorder that `flap launch` adds): the interim demo's graph.
#   flap launch sim scenario:=hover_open_loop duration_s:=2.0 --record runs/sim
graph:
  name: sim
  use_sim_time: false
  args:
    scenario: hover_open_loop
    duration_s: 2.0          # s; <= 0: the scenario's
    pacing: free             # realtime | lockstep | free ('' = the scenario's)
    seed: -1                 # < 0: the scenario's
    subscribers: 1           # wait for the recorder before publishing
nodes:
  - name: sim_node
    package: flap_sim
    executable: sim_node
    end_of_run: true
    parameters:
      - {scenario: $(arg scenario), duration_s: $(arg duration_s), pacing: $(arg pacing), seed: $(arg seed),
         control_period_s: 0.01, lockstep_required: [''], lockstep_timeout_s: 5.0, lockstep_on_timeout: abort,
         wait_for_subscribers: $(arg subscribers), wait_timeout_s: 10.0}
