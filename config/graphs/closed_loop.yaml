# The closed loop over real DDS: simulator + rate filter + ESO + reference + trajectory + attitude
# (+ the recorder, added by `flap launch`). Every control node reads config/control.yaml (its
# `<node>: ros__parameters` block) and the inline overrides below.
#   flap launch closed_loop task:=v_circle attitude_controller:=tau3 trajectory_controller:=u_t1 \
#       scenario:=v_circle pacing:=lockstep --record runs/closed_loop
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
    robot: default
nodes:
  - name: sim_node
    package: flap_sim
    executable: sim_node
    end_of_run: true            # the run ends when the scenario's duration is over
    parameters:
      - {scenario: $(arg scenario), pacing: $(arg pacing)}
  - name: filter_node
    package: flap_control
    executable: filter_node
    parameters: [control.yaml]
  - name: eso_node
    package: flap_control
    executable: eso_node
    parameters: [control.yaml, {robot: $(arg robot)}]
  - name: reference_node
    package: flap_control
    executable: reference_node
    parameters: [control.yaml, {task: $(arg task), robot: $(arg robot)}]
  - name: trajectory_node
    package: flap_control
    executable: trajectory_node
    parameters: [control.yaml, {task: $(arg task), controller: $(arg trajectory_controller), robot: $(arg robot)}]
  - name: attitude_node
    package: flap_control
    executable: attitude_node
    parameters: [control.yaml, {controller: $(arg attitude_controller), use_rate_filter: $(arg use_rate_filter)}]
