"""Quasi-steady blade-element model, reference implementation in plain numpy (docs/model.md section 2).

This module states the equations literally, in 3-D vectors, for all strips of all surfaces of a
batch at once. It is the reference the compiled kernel (kernel.py) is tested against; AeroSystem
uses it when backend='numpy'.

Per strip i of a surface with origin o (world), R world-from-surface, span axis n_S = R s,
chord axis c_hat = R c (leading -> trailing edge), normal n = n_S x c_hat, leading-edge point
r_i = o + R p_i:

- Strip velocity (strip_velocity='strip_point', default): v_i = v_o + omega x (r_i - o), the velocity
  of the strip's own point. 'wing_com_plus_offset' (the authors' convention, only to reproduce the
  published figures): v_i = v_com + omega x (r_i - o), i.e. each strip displaced by (com - o).
  Point acceleration a_i = a_o + omega_dot x d + omega x (omega x d), d = r_i - o; for the authors'
  convention a_i = a_o + omega_dot x d + omega_dot' x e + omega x (omega x (d + e)), e = com - o,
  omega_dot' = omega_dot without its span (hinge) component. Why: the wing's com lies 0.039 m aft of
  the hinge, so with the full omega_dot x e every strip's added-mass force carried the hinge's pitch
  acceleration, an added pitch inertia of 1.41e-6 kg m^2 against the wing's own 1.59e-6 kg m^2, fed
  back from the simulator's one-step-old accelerations: an explicit added-mass loop near its
  stability limit (gain 0.89; 3.3 with the old rotational-force rate), which the stopper impacts
  drove into a blow-up (5.47 N at 14 Hz). With the strip point convention omega_dot's span part never
  enters (the strips lie on the hinge axis). The added momentum leaves out the same rotation: its
  normal flow is y + (omega_S n_S x e) . n (y as below), the flow whose exact rate the acceleration
  above gives, so the added-mass force stays the derivative of a periodic momentum (zero cycle mean);
  the part left out, a derivative itself, is the added pitch inertia. (With the rotation left out of
  the rate only, the turning term m_a y omega x n rectified: -0.07 / -0.25 / -0.57 N at 10 / 14 / 19 Hz.)
- Relative flow u_r = U_inf - v_i (free flow steady: du_r/dt = -a_i); spanwise part removed:
  u_w = u_r - n_S (n_S . u_r).
- alpha = arccos(u_w . c_hat / |u_w|) in [0, pi], evaluated as atan2(|u_w x c_hat|, u_w . c_hat)
  (same angle, accurate near 0 and pi). Rates from the state (no finite differences): the normal
  flow's rate y_dot = d/dt(u_w . n) = du_w/dt . n + u_w . (omega x n), with du_w/dt = du_r/dt -
  n_S_dot (n_S . u_r) - n_S (n_S_dot . u_r + n_S . du_r/dt).
- alpha_dot (the rate in the rotational force, and the per-strip output): the plate's own pitch rate
  relative to the flow, alpha_dot = -sgn(u_w . n) (omega . n_S), omega the surface's angular velocity
  in the world (hinge pitch, stroke and body rotation alike: the air sees only the plate). It is the
  part of d(alpha)/dt that the plate's rotation makes; the part from turning of the flow direction
  (the point's own acceleration: heave, stroke reversal, a stopper impact) is left out: it is no
  rotation of the plate, it makes no rotational (Kramer) circulation, and the quasi-steady
  translational term already follows the new flow direction. Kept in, it acted like an added mass
  C_r / (pi / 4) = 3 times the real one, fed by the simulator's one-step-old accelerations: an
  explicit added-mass loop that blew up with the authors' strip velocity and with fast body
  rotation. With this alpha_dot the rotational force always does negative work on the pitch motion
  (hinge power -(c/2) rho c^2 C_r |u_w| dr (omega . n_S)^2 per strip, axis on the leading edge).
- Translational lift |F_L| = 1/2 rho c |u_w|^2 C_L dr, perpendicular to u_w in the chord plane:
  F_L = 1/2 rho c |u_w|^2 C_L(alpha) dr sgn(u_w . n) (n_S x u_w / |u_w|). With C_L signed (negative
  past pi/2 by the mirror) this points to the side the flow pushes the plate.
- Translational drag F_D = 1/2 rho c |u_w|^2 C_D(alpha) dr u_w / |u_w| (along the relative flow).
- Rotational force F_r = rho c^2 alpha_dot |u_w| C_r dr sgn(u_w . n) n: magnitude
  rho c^2 |alpha_dot| |u_w| C_r dr, normal to the wing, signed by the pitch rate (on the side of the
  translational normal force when the angle of attack grows); C_r = pi (0.75 - x0_hat).
- Added mass: the section's added momentum is P = -m_a (u_w . n) n per strip (m_a = rho pi c^2 / 4
  dr, the flat plate's 2-D added mass, normal to the plate), and the force on the plate is -dP/dt:
  F_a = m_a d/dt((u_w . n) n) = m_a (y_dot n + (u_w . n) omega x n).
  The normal part m_a y_dot n = (rho pi c^2 / 4) dr d/dt(|u_w| sin alpha) sgn(u_w . n) n is Sane &
  Dickinson's (2002) standard form, (u_w . du_w/dt) / |u_w| sin alpha + |u_w| alpha_dot cos alpha with
  alpha_dot the full rate of alpha (the published paper prints |du_w/dt| alpha cos alpha, dimensionally
  inconsistent). The rest is the turning of the added momentum with the plate: chordwise, the
  flat-plate Kirchhoff term m_22 v_n omega of falling-plate models; spanwise (rotation about the
  chord, e.g. the stroke at zero pitch), the outward 'centrifugal' force of the added mass. Why
  these are kept, against the 'normal to the wing' of the spec: without them the force is not a time derivative of a periodic
  quantity and rectifies; for the X-wing's passive pitch at 11 Hz the normal-only form gave a cycle
  mean of 0.077 N upward (29 % of the weight) from a non-circulatory term, whose flow carries no
  vorticity and so cannot give a mean force. With it, the cycle mean of F_a is zero for any periodic
  motion. All parts act at the added-mass centre of pressure; the chordwise part has no moment about
  the hinge (it acts along the chord line).
- Centres of pressure, fraction d of the chord from the leading edge: translational d_t = alpha/pi for
  alpha <= pi/2, mirrored past pi/2 ('chord': (pi - alpha)/pi from the trailing edge, = alpha/pi from
  the leading edge; 'angle': (pi - alpha)/pi from the leading edge); rotational 1/2; added mass 9/16.
  Each force acts at r_i + d c c_hat; the strip moment is taken about the surface origin o.
- Below min_speed the strip has no translational and no rotational force (alpha = alpha_dot = 0).

Free flow may be given per surface (B, S, 3) and per strip (B, M, 3) (summed), world frame, m/s.
"""
from __future__ import annotations

import numpy as np


def _cross(a, b):
    return np.cross(a, b)


def _dot(a, b):
    return np.einsum('...k,...k->...', a, b)


def reference_evaluate(geo, prm, kin, flow_surface, flow_strip, point):
    """Evaluate all strips of a batch. geo: SystemGeometry; prm: KernelParams; kin: dict of (B, S, ...)
    arrays origin, R, v, omega, acc, omega_dot, com, v_com; flow_surface (B, S, 3); flow_strip (B, M, 3);
    point (B, S, 3) moment reference point per surface. Returns a dict of arrays (see AeroResult)."""
    surf = geo.strip_surface
    o = kin['origin'][:, surf]
    R = kin['R'][:, surf]
    w = kin['omega'][:, surf]
    wd = kin['omega_dot'][:, surf]
    n_s = np.einsum('bmij,mj->bmi', R, geo.span_axis[surf])
    c_hat = np.einsum('bmij,mj->bmi', R, geo.chord_axis[surf])
    n = _cross(n_s, c_hat)
    d = np.einsum('bmij,mj->bmi', R, geo.leading_edge)          # r_i - o
    r = o + d
    if prm.authors_velocity:
        v_base = kin['v_com'][:, surf]
        e = kin['com'][:, surf] - o
        # the offset's acceleration without the angular acceleration about the span (hinge) axis
        wd_off = wd - n_s * _dot(wd, n_s)[..., None]
    else:
        v_base = kin['v'][:, surf]
        e = np.zeros_like(d)
        wd_off = wd
    d_eff = d + e
    vel = v_base + _cross(w, d)
    acc = kin['acc'][:, surf] + _cross(wd, d) + _cross(wd_off, e) + _cross(w, _cross(w, d_eff))
    u_r = flow_surface[:, surf] + flow_strip - vel
    du_r = -acc
    u_w = u_r - n_s * _dot(n_s, u_r)[..., None]
    n_s_dot = _cross(w, n_s)
    du_w = du_r - n_s_dot * _dot(n_s, u_r)[..., None] - n_s * (_dot(n_s_dot, u_r) + _dot(n_s, du_r))[..., None]
    speed = np.linalg.norm(u_w, axis=-1)
    moving = speed > prm.min_speed
    safe = np.where(moving, speed, 1.0)
    alpha = np.where(moving, np.arctan2(np.linalg.norm(_cross(u_w, c_hat), axis=-1), _dot(u_w, c_hat)), 0.0)
    x = _dot(u_w, c_hat)
    y = _dot(u_w, n)
    x_dot = _dot(du_w, c_hat) + _dot(u_w, _cross(w, c_hat))
    y_dot = _dot(du_w, n) + _dot(u_w, _cross(w, n))
    sgn = np.where(y >= 0.0, 1.0, -1.0)
    omega_s = _dot(w, n_s)
    alpha_dot_flow = np.where(moving, sgn * (x * y_dot - y * x_dot) / safe ** 2, 0.0)   # full d(alpha)/dt
    alpha_dot = np.where(moving, -sgn * omega_s, 0.0)                                  # plate's pitch rate

    c = geo.chord[None, :]
    dr = geo.width[None, :]
    c_l, c_d = prm.model.coefficients(alpha)
    q = 0.5 * prm.rho * c * speed ** 2 * dr
    u_hat = u_w / safe[..., None]
    lift = np.where(moving[..., None], (q * c_l * sgn)[..., None] * _cross(n_s, u_hat), 0.0)
    drag = np.where(moving[..., None], (q * c_d)[..., None] * u_hat, 0.0)
    rot = (prm.rho * c ** 2 * alpha_dot * speed * prm.c_r * dr * sgn)[..., None] * n
    sin_a, cos_a = np.sin(alpha), np.cos(alpha)
    am_scale = np.pi * prm.rho * c ** 2 / 4.0 * dr
    am_moving = (_dot(u_w, du_w) / safe * sin_a + speed * alpha_dot_flow * cos_a) * sgn
    # the normal flow of the added momentum: y without the offset's rotation about the hinge (zero
    # for strip_point), the flow whose exact rate y_dot is (acc leaves out the same rotation)
    y_am = y + _dot(_cross(n_s * omega_s[..., None], e), n)
    am = am_scale[..., None] * (np.where(moving, am_moving, y_dot)[..., None] * n + y_am[..., None] * _cross(w, n))

    d_t = alpha / np.pi
    if prm.cop_mirror_angle:
        d_t = np.where(alpha > 0.5 * np.pi, (np.pi - alpha) / np.pi, d_t)
    cop_t = r + (d_t * c)[..., None] * c_hat
    cop_r = r + (prm.cop_rotational * c)[..., None] * c_hat
    cop_a = r + (prm.cop_added_mass * c)[..., None] * c_hat
    force = lift + drag + rot + am
    moment = (_cross(cop_t - o, lift + drag) + _cross(cop_r - o, rot) + _cross(cop_a - o, am))

    B, S = kin['origin'].shape[:2]
    force_total = np.zeros((B, S, 3))
    moment_origin = np.zeros((B, S, 3))
    lift_total = np.zeros((B, S, 3))
    for s in range(S):
        sl = slice(geo.start[s], geo.start[s + 1])
        force_total[:, s] = force[:, sl].sum(axis=1)
        moment_origin[:, s] = moment[:, sl].sum(axis=1)
        lift_total[:, s] = lift[:, sl].sum(axis=1)
    n_s_surf = np.einsum('bsij,sj->bsi', kin['R'], geo.span_axis)
    hinge = _dot(moment_origin, n_s_surf)
    moment_point = moment_origin + _cross(kin['origin'] - point, force_total)
    n_surf = np.cross(n_s_surf, np.einsum('bsij,sj->bsi', kin['R'], geo.chord_axis))
    return dict(point=r, u_w=u_w, alpha=alpha, alpha_dot=alpha_dot, lift=lift, drag=drag, rotational=rot,
                added_mass=am, cop_fraction=d_t, cop_translational=cop_t, cop_rotational=cop_r, cop_added_mass=cop_a,
                force=force, moment=moment, force_total=force_total, moment_origin=moment_origin,
                moment_point=moment_point, hinge_moment=hinge, lift_total=lift_total, span_axis=n_s_surf,
                chord_axis=np.einsum('bsij,sj->bsi', kin['R'], geo.chord_axis), normal_axis=n_surf)
