# The default robot: the authors' X-wing tailed flapping robot (docs/model.md section 1).
# Read by flap_sim.robot.load_robot (schema ROBOT_SCHEMA there). Units: SI, angles in radians.
#
# Every body's frame, mass, centre of mass, inertia, joint anchor and axis comes from the authors'
# published Webots model SimpleFlapper0.proto (not shipped here; a Webots Solid's translation and
# rotation = the body frame in its parent; the HingeJoint anchor = the body origin; the HingeJoint
# axis is written here in the PARENT frame, as in the proto; inertia = [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]
# about the centre of mass in body axes, as the proto's inertiaMatrix), except where a comment says
# otherwise. Body frame: FLU (X ventral, Y left, Z up).
robot:
  name: xwing
  description: "authors' X-wing tailed robot: two crank-driven links with four passively pitching wings, fixed horizontal tail, servo rudder"
  physics:
    timestep: 1 ms                 # simulator step: sensors, commands, outputs, sim time
    # MuJoCo steps per simulator step, each with its own aerodynamics. The passive pitch hinge
    # (wing inertia 1.6e-6 kg m^2 about the leading edge) coupled explicitly to the blade-element
    # forces goes unstable at one 1 ms step above ~12 Hz (pitch overruns the stoppers, forces of
    # ~10 N); at 0.25 ms it stays within its stoppers and symmetric (checked at 19 Hz).
    # In free flight 0.25 ms is not enough: the body's own rocking (wing momentum along X, from the
    # proto's 150 deg spar geometry) couples back through the explicit aerodynamics and at 4 substeps
    # inflates the wings' X force 4x (std 0.71 N vs 0.18 N held) and cuts the mean thrust to 0.80 of
    # the held value at 14.1 Hz. Measured free/held thrust ratio at 14.1 Hz, zero bias, over cycles 2-8
    # of an open-loop start: 4 substeps 0.80, 6: 0.95, 8: 0.965, 12..32: 0.96; held thrust 0.264 /
    # 0.271 / 0.281 / 0.286 N at 4 / 8 / 16 / 32 (first-order convergence). 8 is the cheapest count at
    # which free flight agrees with 16..32 (about 1.5-2x the wall time of 4). `flap study substeps`
    # measures what needs the substeps (stoppers, free-body coupling; docs/performance.md).
    substeps: 8
    integrator: implicitfast       # the stiff crank servo's damping is integrated implicitly
    gravity: [0.0, 0.0, -9.81]     # m/s^2, world ENU
  multibody:
    source: spec                   # spec (bodies below, built with mujoco.MjSpec) | mjcf | urdf (file:)
    root: torso                    # gets the free joint (or the fixed-body hold)
    bodies:
      - name: torso
        parent: world
        # The paper gives the body 0.022 kg (docs/model.md section 1); the proto's torso is 0.017863 kg.
        # We use the paper's mass with the proto's centre of mass and the proto's inertia scaled by the mass
        # ratio 0.022 / 0.017863 (same mass distribution): proto [1.591e-05, 8.4497e-06, 7.5219e-06,
        # 1.0885e-22, 6.1248e-09, -4.6413e-22].
        mass: 0.022 kg
        com: [-0.007011, 0.0, -0.048824]
        inertia: [1.959469e-05, 1.040662e-05, 9.263942e-06, 0.0, 7.543279e-09, 0.0]
        mesh: body.obj
        rgba: [0.5, 0.5, 0.55, 1.0]
        collision: true
      - name: link_LU_RD            # carries the left-upper and right-lower wings
        parent: torso
        pos: [-0.00773, 0.0, 0.096152]
        rotation: [0.0, 0.0, 1.0, 2.3663]        # axis x, y, z, angle (rad), as the proto
        mass: 0.000044 kg
        com: [0.000435, 0.001623, -0.00075]
        inertia: [2.2282e-10, 2.2771e-09, 2.4851e-09, 5.9301e-10, 1.1655e-14, -3.1304e-15]
        joint: {name: flap_LU_RD, axis: [0.0, 0.0, 1.0]}
      - name: wing_LU
        parent: link_LU_RD
        pos: [0.016119, -0.00025, 0.00025]
        rotation: [1.0, 0.0, 0.0, 1.5708]
        mass: 0.000751 kg
        com: [0.058942, -0.039173, -0.00025]
        inertia: [4.3665e-07, 9.9269e-07, 1.4293e-06, -1.7757e-07, -2.462e-14, -2.7347e-14]
        joint: {name: pitch_LU, axis: [-1.0, 0.0, 0.0]}
        mesh: wing_LU.obj
        rgba: [0.8, 0.8, 0.9, 0.6]
      - name: wing_RD
        parent: link_LU_RD
        pos: [-0.013837, 0.008272, 0.000251]
        rotation: [0.185314, 0.693379, 0.696336, 2.771745]
        mass: 0.000751 kg
        com: [0.058992, -0.039098, -0.00025]
        inertia: [4.371e-07, 9.9223e-07, 1.4293e-06, -1.7829e-07, 1.3919e-14, -3.6397e-14]
        joint: {name: pitch_RD, axis: [0.866025, -0.5, 0.0]}
        mesh: wing_LU.obj
        rgba: [0.8, 0.8, 0.9, 0.6]
      - name: link_LD_RU            # carries the left-lower and right-upper wings
        parent: torso
        pos: [-0.00773, 0.0, 0.098652]
        rotation: [0.0, 0.0, 1.0, 1.374631]
        mass: 0.000044 kg
        com: [0.000435, 0.001623, -0.00075]
        inertia: [2.228176e-10, 2.277063e-09, 2.485136e-09, 5.930095e-10, 1.170163e-14, -3.126044e-15]
        joint: {name: flap_LD_RU, axis: [0.0, 0.0, 1.0]}
      - name: wing_LD
        parent: link_LD_RU
        pos: [0.016119, 0.00025, 0.00025]
        rotation: [1.0, 0.0, 0.0, 1.570796]
        mass: 0.000751 kg
        com: [0.058942, -0.039173, 0.00025]
        inertia: [4.3665e-07, 9.9269e-07, 1.4293e-06, -1.7758e-07, -1.017e-14, -3.1281e-14]
        joint: {name: pitch_LD, axis: [-1.0, 0.0, 0.0]}
        mesh: wing_LU.obj
        rgba: [0.8, 0.8, 0.9, 0.6]
      - name: wing_RU
        parent: link_LD_RU
        pos: [-0.014084, 0.007843, 0.00025]
        rotation: [0.186157, 0.694747, 0.694747, 2.773493]
        mass: 0.000751 kg
        com: [0.058942, -0.039173, 0.00025]
        inertia: [4.3665e-07, 9.9269e-07, 1.4293e-06, -1.7757e-07, -2.3845e-14, -2.7554e-14]
        joint: {name: pitch_RU, axis: [0.866025, -0.5, 0.0]}
        mesh: wing_LU.obj
        rgba: [0.8, 0.8, 0.9, 0.6]
      - name: rudder
        parent: torso
        pos: [-0.01318, -0.00025, -0.15346]
        rotation: [-0.583243, 0.583241, 0.565383, 2.112443]
        mass: 0.001893 kg
        com: [0.03312, 0.032909, 0.00025]
        inertia: [6.3928e-07, 6.3788e-07, 1.2771e-06, -8.9877e-08, 5.6803e-18, 6.0448e-18]
        joint: {name: rudder_hinge, axis: [1.0, 0.000004, 0.0]}
        mesh: rudder.obj
        rgba: [0.9, 0.5, 0.2, 0.8]
        collision: true
  # Passive pitch (docs/model.md section 1): each wing's hinge carries a torsional spring about the bias
  # angle its servo sets, with stoppers at +-stop about the bias. The stoppers are MuJoCo joint
  # limits with time constant stop_timeconst (default 2 ms = 2 steps, the stiffest stable at 1 ms).
  passive_hinges:
    - {joint: pitch_LU, stiffness: 0.025 N m/rad, stop: 0.7853981634 rad, bias_servo: wing_bias_left, bias_sign: -1.0}
    - {joint: pitch_LD, stiffness: 0.025 N m/rad, stop: 0.7853981634 rad, bias_servo: wing_bias_left, bias_sign: -1.0}
    - {joint: pitch_RU, stiffness: 0.025 N m/rad, stop: 0.7853981634 rad, bias_servo: wing_bias_right, bias_sign: 1.0}
    - {joint: pitch_RD, stiffness: 0.025 N m/rad, stop: 0.7853981634 rad, bias_servo: wing_bias_right, bias_sign: 1.0}
  # bias_sign: hinge angle = bias_sign * bias command. The pitch axes point from each wing's tip to
  # its root, so a positive hinge angle swings a left wing's trailing edge ventrally and a right
  # wing's dorsally; the signs make a positive bias (docs/model.md 4.7: positive = dorsal) move every
  # trailing edge towards body -X (test: tests/sim/test_robot.py).
  drives:
    cranks:
      # Stroke phi = amplitude sin(theta) + mean, theta' = 2 pi f (docs/model.md section 1); f follows the
      # command at most frequency_slew per second. Each joint is driven to sign * phi + offset by a
      # stiff PD servo (force kp (target - q) + kv (target' - q')), so the crank's reaction acts on
      # the torso. offset: the proto's two links stand 4.34 deg off mirror symmetry; -0.03787 rad on
      # both makes the left and right wings mirror images at every stroke angle.
      - name: stroke
        command: flap_frequency
        amplitude: 0.3926990817 rad      # pi/8
        mean: 0.3926990817 rad           # pi/8: phi in [0, pi/4], peak-to-peak pi/4
        frequency_range: [0.0, 40.0]     # Hz, limits of the commanded frequency
        frequency_slew: 40.0             # Hz/s, motor spin-up (assumed: the paper gives none)
        kp: 200.0 N m/rad
        kv: 1.0                          # N m s/rad
        joints:
          - {joint: flap_LU_RD, sign: 1.0, offset: -0.03787 rad}
          - {joint: flap_LD_RU, sign: -1.0, offset: -0.03787 rad}
    servos:
      # spring_bias: the servo output is the passive hinges' spring equilibrium (and stopper centre);
      # position: a PD position servo on a joint.
      - {name: wing_bias_left, command: wing_bias_left, kind: spring_bias, range: [-0.7853981634, 0.7853981634], slew: 10.471975512 rad/s}
      - {name: wing_bias_right, command: wing_bias_right, kind: spring_bias, range: [-0.7853981634, 0.7853981634], slew: 10.471975512 rad/s}
      # Rudder: the paper gives the range; the slew is taken equal to the bias servos' (pi/3 per 0.1 s).
      - {name: rudder, command: rudder, kind: position, joint: rudder_hinge, range: [-0.7853981634, 0.7853981634],
         slew: 10.471975512 rad/s, kp: 0.5 N m/rad, kv: 0.005}
  # Aerodynamic surfaces: strip table (config/geometry, via flap_sim.aero.load_strip_table) placed in
  # the body frame of `body`: leading-edge points at origin + x_i span_axis, chords along chord_axis
  # (leading -> trailing edge). induced: produce (its translational lift drives the actuator-disk
  # flow), receive (it sees that flow after the wake delay over `distance`), both or none.
  surfaces:
    - {name: wing_LU, body: wing_LU, table: [geometry/SimpleFlapper0Wing40BLE_X_pos.npy, geometry/SimpleFlapper0Wing40BLE_Y_pos.npy],
       origin: [0.0, 0.0, 0.0], span_axis: [1.0, 0.0, 0.0], chord_axis: [0.0, -1.0, 0.0], induced: produce}
    - {name: wing_LD, body: wing_LD, table: [geometry/SimpleFlapper0Wing40BLE_X_pos.npy, geometry/SimpleFlapper0Wing40BLE_Y_pos.npy],
       origin: [0.0, 0.0, 0.0], span_axis: [1.0, 0.0, 0.0], chord_axis: [0.0, -1.0, 0.0], induced: produce}
    - {name: wing_RU, body: wing_RU, table: [geometry/SimpleFlapper0Wing40BLE_X_pos.npy, geometry/SimpleFlapper0Wing40BLE_Y_pos.npy],
       origin: [0.0, 0.0, 0.0], span_axis: [1.0, 0.0, 0.0], chord_axis: [0.0, -1.0, 0.0], induced: produce}
    - {name: wing_RD, body: wing_RD, table: [geometry/SimpleFlapper0Wing40BLE_X_pos.npy, geometry/SimpleFlapper0Wing40BLE_Y_pos.npy],
       origin: [0.0, 0.0, 0.0], span_axis: [1.0, 0.0, 0.0], chord_axis: [0.0, -1.0, 0.0], induced: produce}
    # Horizontal tail: fixed plate in the torso's y-z plane, leading edge along body Y at the top
    # (z = -0.150 m, so the trailing edge of the 0.0735 m chord meets the mesh's -0.2235 m), chord down.
    - {name: tail_horizontal, body: torso, table: [geometry/SimpleFlapper0Tail_H20BLE_X_pos.npy, geometry/SimpleFlapper0Tail_H20BLE_Y_pos.npy],
       origin: [-0.0105, 0.0, -0.150], span_axis: [0.0, 1.0, 0.0], chord_axis: [0.0, 0.0, -1.0], induced: receive, distance: 0.15 m}
    # Rudder: leading edge on the hinge line (rudder frame +y = body -X), chord along rudder +x (body -Z).
    - {name: rudder, body: rudder, table: [geometry/SimpleFlapper0Tail_V20BLE_X_pos.npy, geometry/SimpleFlapper0Tail_V20BLE_Y_pos.npy],
       origin: [0.0, 0.0, 0.0], span_axis: [0.0, 1.0, 0.0], chord_axis: [1.0, 0.0, 0.0], induced: receive, distance: 0.15 m}
  # IMU at the torso origin (body frame = IMU frame, contract FRAME_IMU).
  imu_site: {body: torso, pos: [0.0, 0.0, 0.0]}
  flight:
    # Found by the trim study (flap study trim --robot xwing --strip-velocity strip_point): mean thrust = weight
    # (0.264723 N) at zero bias, body fixed, strip velocity strip_point.
    # Band = f_hover - 2 .. f_hover + 4 Hz (docs/model.md section 1).
    f_hover: 13.927 Hz
    frequency_band: [11.927, 17.927]     # Hz
  # Torque -> actuator commands of the controllers (flap_control.allocation, docs/model.md 4.7; schema in
  # README flap_control): channel u = clip(gain tau[axis], +-limit) (tau in N m, body FLU); each output
  # = clip(sum weight u + trim, +-limit). These are the paper's gains and limits with the pitch sign
  # checked in simulation (fixed body, cycle-averaged aero moment at f_hover): both biases +0.2 rad
  # (dorsal) give +5.0 mN m about body Y, -0.2 give -5.7, so a positive pitch torque needs a dorsal
  # bias: gain +1 (the authors' -1 pitches this model the wrong way; their bias sign convention
  # differs). Yaw (+0.3: left -, right + gives +6.3 mN m about Z) and roll (-0.5: rudder +0.3 gives
  # -0.24 mN m about X) keep the authors' signs. The default gain set 'xwing_sim' of
  # config/control.yaml scales the pitch and yaw gains (attitude_node.allocation.xwing).
  allocation:
    channels:
      pitch: {axis: y, gain: 1.0, limit: 0.7}       # rad of common wing bias per N m
      yaw: {axis: z, gain: 0.3, limit: 0.3}         # rad of differential bias per N m
      roll: {axis: x, gain: -0.5, limit: 0.8}       # rad of rudder per N m
    outputs:
      wing_bias_left: {mix: {pitch: 1.0, yaw: -1.0}, trim: 0.0, limit: 0.7853981633974483}    # rad, pi/4
      wing_bias_right: {mix: {pitch: 1.0, yaw: 1.0}, trim: 0.0, limit: 0.7853981633974483}    # rad, pi/4
      rudder: {mix: {roll: 1.0}, trim: 0.0, limit: 0.7853981633974483}    # rad, pi/4 (roll moment monotonic)
