# Hardware in the loop without hardware: the controllers fly the SIMULATED robot through the real
# bridge and a serial line, exactly as they fly the real one:
#
#   controllers -> /flap/actuators/command -> bridge_node -> RC frames (Multiprotocol, 100000 8E2)
#   -> pseudo-terminal -> rc_receiver_node (inverse channel map) -> /flap/hil/actuators/command
#   -> sim_node -> its mocap-like pose on /mocap/flapper/pose -> bridge_node -> /flap/pose + /flap/imu
#   -> controllers
#
# The sim's own /flap/pose, /flap/imu and /flap/actuators/command are remapped out of the
# controllers' way (the real robot has no IMU feeding the controllers: the bridge derives /flap/imu
# from mocap). The bridge arms itself once commands and a pose inside the geofence arrive
# (arm_on_ready, a simulation-only switch); until then the receiver holds (hold_until_armed) and the
# sim keeps the scenario's initial hover commands, as if the robot were held at hover until armed.
# The recorder (added by `flap launch`) logs both sides.
#   flap launch config/graphs/hil.yaml --record runs/hil
#   flap launch hil duration_s:=4.0 protocol:=sbus link:=/tmp/my_hil/ttyRC
graph:
  name: hil
  use_sim_time: true
  args:
    scenario: hil_hover                  # config/scenarios/hil_hover.yaml: upright at 1.5 m, free; only the topics HIL uses
    duration_s: 5.0             # s
    # Paced (default): sim_node in lockstep on the RC receiver, which lets the simulated world step past
    # tick t once the controllers have commanded tick t - 10 ms (rc_receiver_node pace_*), so the
    # world waits for their compute on a loaded machine instead of racing it. The link (bridge TX at
    # 50 Hz wall time, the receiver's 70 ms signal loss, the decoding) is as on hardware. Unpaced:
    # pacing:=realtime pace_period_s:=0.0.
    pacing: lockstep
    pace_period_s: 0.01         # s, 0 = the receiver publishes each frame as it comes (realtime pacing)
    task: hover                 # config/tasks.yaml
    attitude_controller: tau3   # the paper's proposed pair (control.yaml's default gain set xwing_sim)
    trajectory_controller: u_t1
    use_rate_filter: true
    robot: default
    protocol: multiprotocol     # multiprotocol | sbus | crsf
    link: /tmp/flap_hil/ttyRC   # the pty's slave as the bridge's serial port
    mocap_topic: /mocap/flapper/pose
    # Failsafe timeouts in simulated time. The real robot's are config/bridge.yaml's 0.2 s / 0.1 s;
    # on a 2-core machine this 10-process graph runs well below real time and delivers in bursts
    # (sim-time gaps of 0.2-0.5 s), so the HIL default is wider.
    # 0 = bridge.yaml's values.
    command_timeout_s: 1.0
    pose_timeout_s: 1.0
    # composed (default): the five control units in one process (flap_control control_node), as in
    # closed_loop.yaml; per_node: each control node its own process (five more processes).
    layout: composed            # composed | per_node
nodes:
  - name: sim_node
    package: flap_sim
    executable: sim_node
    end_of_run: true
    parameters:
      # hold t = 0 until the recorder and the bridge (+ recorder) subscribe to the sim's outputs
      - {scenario: $(arg scenario), duration_s: $(arg duration_s), pacing: $(arg pacing),
         control_period_s: 0.01, lockstep_required: [wing_bias_left, wing_bias_right, rudder, flap_frequency],
         lockstep_timeout_s: 2.0, lockstep_on_timeout: hold,
         wait_for_subscribers: 1, wait_for: ['/flap/pose:2'], wait_timeout_s: 30.0}
    remaps:
      /flap/pose: $(arg mocap_topic)
      /flap/imu: /flap/hil/sim_imu
      /flap/actuators/command: /flap/hil/actuators/command
  - name: rc_receiver_node
    package: flap_bridge
    executable: rc_receiver_node
    parameters:
      - {link: $(arg link), output_topic: /flap/hil/actuators/command, protocol: $(arg protocol),
         hold_until_armed: true, pace_period_s: $(arg pace_period_s), hold_robot: $(arg robot)}
  - name: bridge_node
    package: flap_bridge
    executable: bridge_node
    parameters:
      - {port: $(arg link), protocol: $(arg protocol), mocap_source: ros, mocap_topic: $(arg mocap_topic),
         # arm once the command stream is live (newest command arrived and stamped within 0.05 s of sim
         # time, the pose too) for 0.1 s; unpaced on a loaded machine that may never hold (0 = off)
         arm_on_ready: true, arm_ready_hold_s: 0.1, arm_ready_max_age_s: 0.05,
         command_timeout_s: $(arg command_timeout_s), pose_timeout_s: $(arg pose_timeout_s)}
  # The control nodes take config/control.yaml's values as their declared defaults (gain sets applied),
  # as in closed_loop.yaml. Passing control.yaml as a parameter file made its base allocation gains
  # set ROS parameters, which win over the default set xwing_sim: the HIL robot flew the paper's
  # allocation (wing biases bang-bang at +-0.65..0.78 rad) and was lost.
  - name: control_node
    package: flap_control
    executable: control_node
    when: {layout: composed}
    parameters:
      - {robot: $(arg robot), reference_node: {task: $(arg task)},
         trajectory_node: {controller: $(arg trajectory_controller)},
         attitude_node: {controller: $(arg attitude_controller), use_rate_filter: $(arg use_rate_filter)}}
  - name: filter_node
    package: flap_control
    executable: filter_node
    when: {layout: per_node}
    parameters: []
  - name: eso_node
    package: flap_control
    executable: eso_node
    when: {layout: per_node}
    parameters: [{robot: $(arg robot)}]
  - name: reference_node
    package: flap_control
    executable: reference_node
    when: {layout: per_node}
    parameters: [{task: $(arg task), robot: $(arg robot)}]
  - name: trajectory_node
    package: flap_control
    executable: trajectory_node
    when: {layout: per_node}
    # The differential tracker's numba kernel in plain Python (0.3 ms per tick): its first call
    # (cache load) took 0.3 s of CPU, 1-2 s of wall time on the loaded machine, at the second tick,
    # and the whole control chain stood still meanwhile.
    env: {NUMBA_DISABLE_JIT: '1'}
    parameters: [{task: $(arg task), controller: $(arg trajectory_controller), robot: $(arg robot)}]
  - name: attitude_node
    package: flap_control
    executable: attitude_node
    when: {layout: per_node}
    parameters: [{controller: $(arg attitude_controller), use_rate_filter: $(arg use_rate_filter), robot: $(arg robot)}]
