# The example user attitude controller (flap_control/examples/pd_attitude.py, docs/plugin_controllers.md)
# as ControlStack overrides: {node: {param: value}} on top of config/control.yaml.
attitude_node:
  plugin: flap_control.examples.pd_attitude:PdAttitude
  plugin_params:
    k_R: 2.0                  # N m per unit e_R (tau1's k_R)
    k_Omega: 0.2              # N m s/rad (tau1's k_Omega)
    torque_limit_n_m: 1.0     # N m, per axis
