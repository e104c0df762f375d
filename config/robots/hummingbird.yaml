# A second, clearly different robot: a tailless two-wing flapper in the style of at-scale
# hummingbird robots (e.g. the ~12 g Purdue hummingbird robot, Tu et al. 2020; AeroVironment's
# Nano Hummingbird, 19 g): two wings, each on its own stroke joint with its own actuator and phase
# generator (no shared crank linkage), passive pitch on a torsional spring at each wing root, no
# tail and no induced-flow receiver. Read by flap_sim.robot.load_robot; units SI, angles radians.
#
# THE NUMBERS ARE ILLUSTRATIVE (published-like, not any robot's measured data): 12.0 g total,
# wing length 70 mm, max chord 25 mm (mean 21.9 mm, area 1.53e-3 m^2 per wing, aspect ratio 3.2),
# stroke 120 deg peak-to-peak, flapping near 30 Hz, chosen so that the mean lift of the two
# wings is of the order of the weight at the nominal frequency (the trim study measures it).
# Body frame FLU (X ventral, Y left, Z up): hovering upright, the stroke plane is horizontal.
robot:
  name: hummingbird
  description: "tailless two-wing hummingbird-style robot: each wing on its own direct-drive stroke actuator, passive pitch, no tail"
  physics:
    timestep: 1 ms                 # the simulator step (sensors, controllers)
    substeps: 4                    # MuJoCo steps of 0.25 ms: the light wing's passive pitch needs them
                                   # (at 0.5 ms the pitch and lift were not converged: ~2.5x the lift)
    integrator: implicitfast
    gravity: [0.0, 0.0, -9.81]
  multibody:
    source: spec
    root: torso
    bodies:
      - name: torso                 # frame, two motors with gearboxes, battery, electronics
        parent: world
        mass: 0.0113 kg
        com: [0.0, 0.0, -0.005]
        inertia: [3.2e-06, 2.73e-06, 1.22e-06, 0.0, 0.0, 0.0]   # 20 x 30 x 50 mm box of 11.3 g
        mesh: robots/hummingbird/body.obj
        rgba: [0.35, 0.45, 0.35, 1.0]
        collision: true
      - name: hub_L                 # left motor output (stroke joint about body Z)
        parent: torso
        pos: [0.0, 0.006, 0.02]
        mass: 0.0001 kg
        com: [0.0, 0.0, 0.0]
        inertia: [1.0e-10, 1.0e-10, 1.0e-10, 0.0, 0.0, 0.0]
        joint: {name: stroke_L, axis: [0.0, 0.0, 1.0]}
      - name: wing_L                # wing frame: x = body +Y (span), y = body +Z, chord along -y (down)
        parent: hub_L
        pos: [0.0, 0.004, 0.0]
        rotation: [1.0, 1.0, 1.0, 2.0943951024]
        mass: 0.00025 kg
        com: [0.028, -0.009, 0.0]
        inertia: [1.0e-08, 1.02e-07, 1.12e-07, 0.0, 0.0, 0.0]   # thin plate 70 x 22 mm of 0.25 g
        joint: {name: pitch_L, axis: [0.0, 1.0, 0.0]}       # along the leading edge (parent frame)
        mesh: robots/hummingbird/wing.obj
        rgba: [0.85, 0.85, 0.95, 0.6]
      - name: hub_R
        parent: torso
        pos: [0.0, -0.006, 0.02]
        mass: 0.0001 kg
        com: [0.0, 0.0, 0.0]
        inertia: [1.0e-10, 1.0e-10, 1.0e-10, 0.0, 0.0, 0.0]
        joint: {name: stroke_R, axis: [0.0, 0.0, 1.0]}
      - name: wing_R                # wing frame: x = body -Y (span), y = body +Z, chord along -y (down)
        parent: hub_R
        pos: [0.0, -0.004, 0.0]
        rotation: [1.0, -1.0, -1.0, 2.0943951024]
        mass: 0.00025 kg
        com: [0.028, -0.009, 0.0]
        inertia: [1.0e-08, 1.02e-07, 1.12e-07, 0.0, 0.0, 0.0]
        joint: {name: pitch_R, axis: [0.0, -1.0, 0.0]}
        mesh: robots/hummingbird/wing.obj
        rgba: [0.85, 0.85, 0.95, 0.6]
  # Passive pitch: a torsional spring at each wing root about a fixed (unservoed) equilibrium, the
  # wing plane vertical; stoppers at +-stop (60 deg: such wings rotate further than the X-wing's 45).
  # k chosen so the pitch stays within the stoppers (55 deg at f_hover; illustrative, not measured).
  passive_hinges:
    - {joint: pitch_L, stiffness: 0.006 N m/rad, stop: 1.0471975512 rad}
    - {joint: pitch_R, stiffness: 0.006 N m/rad, stop: 1.0471975512 rad}
  drives:
    cranks:
      # One direct drive per wing (each its own actuator and phase): phi = amplitude sin(theta) + mean,
      # theta' = 2 pi f, the joint tracks sign phi + offset with a PD servo. The left joint is mirrored
      # (sign -1), so a positive phi sweeps both wings ventrally (+X) together. Each wing's frequency
      # flaps at flap_frequency (both on one phase), with amplitude `amplitude` + its sign *
      # stroke_amplitude_difference and mean `mean` + stroke_mean. (A frequency difference would
      # also roll, but the two phases would drift apart and the wings stop sweeping together.)
      - name: stroke_left
        command: flap_frequency               # Hz, common to both wings (the thrust)
        # Direct drive: the controllers also change this wing's stroke amplitude (roll) and both
        # wings' stroke mean (pitch). Ranges: amplitude + |mean| stays below 90 deg (60 + 11.5 + 20).
        amplitude_offset: {command: stroke_amplitude_difference, sign: 1.0, range: [-0.2, 0.2]}    # rad
        mean_offset: {command: stroke_mean, sign: 1.0, range: [-0.35, 0.35]}                     # rad
        amplitude: 1.0471975512 rad   # 60 deg: 120 deg peak-to-peak
        mean: 0.0 rad
        frequency_range: [0.0, 60.0]
        frequency_slew: 200.0         # Hz/s
        kp: 2.0 N m/rad
        kv: 0.01                      # N m s/rad
        joints:
          - {joint: stroke_L, sign: -1.0}
      - name: stroke_right
        command: flap_frequency
        amplitude_offset: {command: stroke_amplitude_difference, sign: -1.0, range: [-0.2, 0.2]}   # rad
        mean_offset: {command: stroke_mean, sign: 1.0, range: [-0.35, 0.35]}                     # rad
        amplitude: 1.0471975512 rad
        mean: 0.0 rad
        frequency_range: [0.0, 60.0]
        frequency_slew: 200.0
        kp: 2.0 N m/rad
        kv: 0.01
        joints:
          - {joint: stroke_R, sign: 1.0}
    servos: []
  surfaces:
    - {name: wing_L, body: wing_L, table: [robots/hummingbird/wing.csv], origin: [0.0, 0.0, 0.0],
       span_axis: [1.0, 0.0, 0.0], chord_axis: [0.0, -1.0, 0.0], induced: none}
    - {name: wing_R, body: wing_R, table: [robots/hummingbird/wing.csv], origin: [0.0, 0.0, 0.0],
       span_axis: [1.0, 0.0, 0.0], chord_axis: [0.0, -1.0, 0.0], induced: none}
  imu_site: {body: torso, pos: [0.0, 0.0, 0.0]}
  flight:
    # Found by the trim study (flap study trim --robot hummingbird --strip-velocity strip_point): mean thrust = weight
    # (0.11772 N) at zero bias, body fixed, strip velocity strip_point.
    # Band = f_hover - 2 .. f_hover + 4 Hz (docs/model.md section 1).
    f_hover: 32.449 Hz
    frequency_band: [30.449, 36.449]     # Hz
  # Torque -> actuator commands (flap_control.allocation; schema in README flap_control). What the
  # direct drives give: a wing's lift grows with its stroke amplitude, so an amplitude difference
  # rolls (left larger: +X); shifting both strokes' mean ventrally (+X) moves the lift ahead of the centre
  # of mass and pitches negatively about Y. No drive gives a cycle-averaged yaw moment (sinusoidal
  # strokes about a body-fixed axis), so no channel answers Z: yaw is left to the flapping's own
  # damping. Signs checked in
  # an open-loop sim (tests/control/test_allocation.py); gains chosen so that the laws' torque units
  # give about the X-wing's closed-loop bandwidth on this lighter body (docs/robots.md).
  allocation:
    channels:
      roll: {axis: x, gain: 0.05, limit: 0.15}      # rad of amplitude difference per N m
      pitch: {axis: y, gain: -0.1, limit: 0.3}      # rad of stroke mean per N m
    outputs:
      stroke_amplitude_difference: {mix: {roll: 1.0}, trim: 0.0, limit: 0.2}    # rad
      stroke_mean: {mix: {pitch: 1.0}, trim: 0.0, limit: 0.35}                   # rad
