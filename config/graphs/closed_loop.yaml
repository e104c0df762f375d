# The closed loop over real DDS: simulator + rate filter + ESO + reference + trajectory + attitude
# (+ the recorder, added by `flap launch`). Every control node declares its parameters with
# config/control.yaml's values as defaults (its `<node>: ros__parameters` block); the inline
# mappings below override them. (control.yaml is not passed as a parameter file: its node-named
# blocks would win over the launcher's inline `/**` overrides.)
#   flap launch closed_loop task:=v_circle attitude_controller:=tau3 trajectory_controller:=u_t1 \
#       scenario:=v_circle pacing:=lockstep --record runs/closed_loop
# layout:=composed (default) runs the five control units in ONE process (flap_control control_node: one
# node, one executor, the units wired in-process like the embedded runner's ControlStack, every topic
# still on DDS), as rclcpp composition does; layout:=per_node runs each control node as its own
# process (five more processes, each waking for the 1 kHz IMU: about twice the CPU, see
# docs/performance.md).
graph:
  name: closed_loop
  use_sim_time: true
  args:
    scenario: v_circle          # config/scenarios/<name>.yaml (robot, duration, start, wind, noise)
    pacing: lockstep            # realtime | lockstep | free
    task: v_circle              # config/tasks.yaml
    attitude_controller: tau3   # tau1 | tau2 | tau3
    trajectory_controller: u_t1 # u_t1 | u_t2 | u_t3
    use_rate_filter: true
    robot: default              # robot config (config/robots/<name>.yaml): flown by sim_node and the controllers
    duration_s: 0.0             # s; <= 0: the scenario's duration
    layout: composed            # composed | per_node
nodes:
  - &sim_node
    name: sim_node
    package: flap_sim
    executable: sim_node
    when: {layout: per_node}
    end_of_run: true            # the run ends when the scenario's duration is over
    parameters:
      # lockstep: each tick waits for every actuator name the robot listens to ('*'; X-wing: the
      # attitude node's biases + rudder, the reference or trajectory node's flap_frequency), all
      # stamped with the tick. A tick not answered within
      # 2 s (the very first one, while DDS discovery is still matching the control nodes to the
      # best-effort sensor topics) is stepped over holding the last commands, with a warning.
      # Before t = 0 it waits (up to wait_timeout_s) until every control node's inputs are subscribed
      # (wait_for: pose by ESO, reference and attitude; ...) and, with a recorder in the graph, until
      # the recorder subscribes to each of these topics too, so the bag holds the control topics from
      # t = 0 (wait_for_recorder adds the recorder to every count). Then 1.5 s for the control nodes'
      # subscriptions to each other (0.5 s left the attitude node without the t = 0 rates in about
      # 1 run of 7 on a loaded 2-core machine: it answered t = 0 with neutral outputs).
      - &sim_params
        {scenario: $(arg scenario), robot: $(arg robot), pacing: $(arg pacing), duration_s: $(arg duration_s),
         control_period_s: 0.01, lockstep_required: ['*'],
         lockstep_timeout_s: 2.0, lockstep_on_timeout: hold, wait_for_subscribers: 1, wait_timeout_s: 20.0,
         wait_for: ['/flap/pose:3', '/flap/imu:1', '/flap/imu/filtered:0', '/flap/control/thrust:1',
                    '/flap/odom:1', '/flap/eso/disturbance:1', '/flap/setpoint/position:1',
                    '/flap/setpoint/attitude:1', '/flap/actuators/command:1', '/flap/control/torque:0',
                    '/flap/control/status:0'],
         wait_for_recorder: true, start_settle_s: 1.5}
  # composed: the control process subscribes to the sensors once; its outputs have the recorder only
  - <<: *sim_node
    when: {layout: composed}
    parameters:
      - *sim_params
      - {wait_for: ['/flap/pose:1', '/flap/imu:1', '/flap/imu/filtered:0', '/flap/control/thrust:0',
                    '/flap/odom:0', '/flap/eso/disturbance:0', '/flap/setpoint/position:0',
                    '/flap/setpoint/attitude:0', '/flap/actuators/command:1', '/flap/control/torque:0',
                    '/flap/control/status:0']}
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
    parameters: [{task: $(arg task), controller: $(arg trajectory_controller), robot: $(arg robot)}]
  - name: attitude_node
    package: flap_control
    executable: attitude_node
    when: {layout: per_node}
    parameters: [{controller: $(arg attitude_controller), use_rate_filter: $(arg use_rate_filter), robot: $(arg robot)}]
