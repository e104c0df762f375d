# Two talkers and (added by `flap launch`) the recorder: the foundation's multi-process test graph
# and the interim demo's graph.   flap launch record_test --record runs/record_test
graph:
  name: record_test
  use_sim_time: false
  args:
    count: 40          # messages per talker
    rate_hz: 50.0      # Hz
    subscribers: 1     # each talker waits for this many matched subscriptions (the recorder)
nodes:
  - name: chatter
    package: flap_msgs_py
    executable: talker
    parameters:
      - {topic: /chatter, type: string, prefix: hello, qos: reliable, count: $(arg count),
         rate_hz: $(arg rate_hz), wait_for_subscribers: $(arg subscribers)}
  - name: pose_talker
    package: flap_msgs_py
    executable: talker
    end_of_run: true
    parameters:
      - {topic: /flap/pose, type: pose, qos: sensor, count: $(arg count), rate_hz: $(arg rate_hz),
         step_m: 0.01, step_rad: 0.01, wait_for_subscribers: $(arg subscribers), match_settle_s: 0.3}
