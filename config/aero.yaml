# Quasi-steady blade-element aerodynamics and wing-tail interaction (docs/model.md sections 2 and 3).
# Read by flap_sim.aero.params.load_aero_params (schema AERO_SCHEMA there). Names follow docs/model.md.
aero:
  rho: 1.29 kg/m^3              # air density
  Re: 7000                      # mean Reynolds number (Lee 2016 coefficients)
  coefficient_model: lee2016    # lee2016 | dickinson1999
  x0_hat: 0.0                   # chordwise pitch-axis position / chord (0: axis on the leading edge); C_r = pi (0.75 - x0_hat)
  # Centres of pressure, fraction of the chord from the leading edge.
  # Translational: d_t = alpha/pi for alpha <= pi/2; past pi/2 the flow meets the trailing edge first and the
  # fraction is mirrored: chord (default) = (pi - alpha)/pi measured from the trailing edge (= alpha/pi from
  # the leading edge); angle = (pi - alpha)/pi measured from the leading edge.
  cop_translational_mirror: chord
  cop_rotational: 0.5
  cop_added_mass: 0.5625        # 9/16
  # strip_point: velocity of each strip's own point (physically right, default).
  # wing_com_plus_offset: the authors' convention (surface com velocity + omega x strip offset), only to
  # reproduce the published figures (docs/model.md section 1, 'Hover frequency').
  strip_velocity: strip_point
  min_speed: 1.0e-9 m/s         # below this relative speed a strip has no translational/rotational force
  induced_flow:
    S_d: 0.0353 m^2             # actuator-disk area, pi 0.15^2 / 2
    wing_to_tail_distance: 0.15 m
    history_capacity: 1000 ms   # wake history; a longer delay means no induced flow at the tails
