# The recorder node (flap_msgs_py recorder_node): records every topic into a ROS 2 bag folder
# (<output_dir>/<bag_name>.mcap + metadata.yaml). `flap launch --record DIR` sets output_dir.
recorder:
  ros__parameters:
    output_dir: ''              # bag folder; '' -> runs/record_<UTC date-time> under the working folder
    bag_name: ''                # file stem; '' -> the folder's name
    discovery_period_s: 0.2     # s, how often the graph is searched for new topics
    include_regex: ''           # record only topics matching this regex ('' = every topic)
    exclude_regex: '^/parameter_events$'   # never record topics matching this regex ('' = none)
    queue_depth: 1000           # messages kept per subscription between executor turns
    chunk_period_s: 0.5         # s (wall), longest a chunk stays open: bounds the loss on SIGKILL
    chunk_size_bytes: 1048576   # bytes (uncompressed), a chunk closes at this size
    # s (wall) the recorder lets messages gather after taking them, before its next executor turn:
    # one wait-set round per batch instead of one per message (at ~2000 messages/s of the closed
    # loop, that round was most of its CPU); queue_depth must hold a batch of the fastest topic
    batch_period_s: 0.01
    drain_s: 0.3                # s (wall) spent receiving in-flight messages after SIGINT/SIGTERM
    presubscribe_contract: true # subscribe to the contract's topics at start (their first messages are kept)
    # Also write /flap/actuators/command_merged: the per-node actuator commands merged by joint name,
    # one JointState per control tick (flap_msgs_py.command_merge); /flap/actuators/command is kept as sent.
    merge_commands: true
    merge_max_open_ticks: 50    # ticks waiting for a missing node's joints before the oldest is written held
    run_metadata: ''            # what flew (YAML mapping or file; `flap launch --record` fills it from the graph)
