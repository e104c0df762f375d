# The heavy-rudder variant of config/sweeps/rudder_authority_a.yaml. What rudder does the X-wing need to hold attitude task (a) with tau3? Task (a): Omega_d =
# [pi/2, 0, 0] rad/s from the identity attitude, hover frequency, position uncontrolled, ground
# disabled (docs/model.md 5). The rudder answers roll (config/robot.yaml allocation); its moment is
# about +-1.6 mN m at +-45 deg, against about 19.5 mN m of restoring roll moment per 1 m/s of side
# flow (docs/control_tuning.md, "Roll authority"). The sweep resizes the rudder's strip table
# (robot_model.surfaces.rudder.scale s: span and chord, so the area grows with s^2) and moves its
# hinge down the body (the arm below the centre of mass, via the rudder body's position). The rudder
# stays a plate of the same thickness: mass x s^2, inertia x s^4, centre of mass x s in its plane;
# its servo's stiffness and damping grow with the hinge moment, x s^3. The controllers keep the
# nominal robot (same allocation gains): the question is what surface it takes.
#   flap sweep config/sweeps/rudder_authority_a_plate.yaml --out out/rudder_authority_a_plate
sweep:
  name: rudder_authority_a_plate
  seed: 20240802
  base:
    inline:
      name: rudder_authority_a_plate
      description: attitude task (a), tau3, rudder size and arm from the sweep
      robot: default
      duration: 12.0 s
      task: a
      attitude_controller: tau3
      ground: {enabled: false}
      sensor_noise: true
      # Topics the metrics do not read are off: writing them costs more than the physics.
      publish: {aero_elements: 0 Hz, aero_markers: 0 Hz, clock: 0 Hz, joint_states: 0 Hz, induced_velocity: 0 Hz, status: 0 Hz}
  design: grid
  draws: 1
  parameters:
    robot_model.surfaces.rudder.scale: {values: [1.0, 1.25, 1.5, 2.0, 3.0]}
    # hinge height below the body origin, m (nominal 0.15346 m; the centre of mass is at -0.0488 m)
    rudder_hinge_depth_m: {values: [0.15346, 0.2, 0.25, 0.3], to_scenario: false}
  derived:
    robot_model.multibody.bodies.rudder.pos: "[-0.01318, -0.00025, -rudder_hinge_depth_m]"
    robot_model.multibody.bodies.rudder.mass: "0.001893 * robot_model_surfaces_rudder_scale ** 2"
    robot_model.multibody.bodies.rudder.com: "[0.03312 * robot_model_surfaces_rudder_scale, 0.032909 * robot_model_surfaces_rudder_scale, 0.00025]"
    robot_model.multibody.bodies.rudder.inertia: "[6.3928e-07 * robot_model_surfaces_rudder_scale ** 4, 6.3788e-07 * robot_model_surfaces_rudder_scale ** 4, 1.2771e-06 * robot_model_surfaces_rudder_scale ** 4, -8.9877e-08 * robot_model_surfaces_rudder_scale ** 4, 0.0, 0.0]"
    robot_model.drives.servos.rudder.kp: "0.5 * robot_model_surfaces_rudder_scale ** 3"
    robot_model.drives.servos.rudder.kv: "0.005 * robot_model_surfaces_rudder_scale ** 3"
  metrics: [psi_max, psi_rms]
  objective: {metric: psi_rms, goal: min}
