# The real robot: bridge_node (mocap in, RC frames out over the serial TX module, failsafes) and the
# same control nodes as closed_loop.yaml (+ the recorder with `flap launch ... --record`); no
# simulator, wall time (use_sim_time false: the bridge never arms on sim time on a real port).
# The bridge starts disarmed: arm with `flap arm` once `flap status` says `ready yes`.
# Stopping the launcher (Ctrl-C) stops the bridge last, so its failsafe frames go out after the
# controllers have stopped.
#   flap launch flight port:=/dev/ttyUSB0 protocol:=multiprotocol --record runs/flight1
#   flap launch flight mocap_source:=qualisys qualisys_host:=192.168.1.10 qualisys_body:=flapper
graph:
  name: flight
  use_sim_time: false
  args:
    port: /dev/ttyUSB0          # the TX module's serial port
    protocol: multiprotocol     # multiprotocol | sbus | crsf
    mocap_source: ros           # ros (PoseStamped on mocap_topic) | qualisys (qtm-rt client)
    mocap_topic: /mocap/flapper/pose
    qualisys_host: ''           # '' = config/bridge.yaml's mocap.qualisys values
    qualisys_body: ''
    task: hover                 # config/tasks.yaml
    attitude_controller: tau3   # tau1 | tau2 | tau3
    trajectory_controller: u_t1 # u_t1 | u_t2 | u_t3
    use_rate_filter: true
    robot: default
    # composed (default): the five control units in one process (flap_control control_node), as in
    # closed_loop.yaml; per_node: each control node its own process.
    layout: composed            # composed | per_node
nodes:
  - name: bridge_node
    package: flap_bridge
    executable: bridge_node
    stop_last: true
    parameters:
      - {port: $(arg port), protocol: $(arg protocol), mocap_source: $(arg mocap_source),
         mocap_topic: $(arg mocap_topic), qualisys_host: $(arg qualisys_host), qualisys_body: $(arg qualisys_body)}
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
