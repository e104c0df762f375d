"""Physics review of the blade-element terms (rotational force, added mass) and their coupling.

Each test guards a bug found in review (see flap_sim/aero/blade_element.py's docstring):
- the rotational force used the full rate of the flow angle, so a point's acceleration (heave, stroke
  reversal, a stopper impact) made rotational force: an extra added mass 3x the real one, fed by
  one-step-old accelerations; it must follow the plate's pitch rate only and never do positive work
  on the pitch motion;
- the added-mass force kept only the normal part of the added momentum's derivative and rectified
  (a cycle mean of 29 % of the weight at 11 Hz); as -dP/dt of a periodic P its cycle mean is zero;
- with the authors' strip velocity (wing_com_plus_offset) the hinge's pitch acceleration entered every
  strip through the com offset and the coupled simulation blew up (5.47 N mean thrust at 14 Hz); left
  out of the rate alone, the added-mass force rectified (its flow and its rate must leave out the same).
"""
import math

import numpy as np
import pytest

from flap_sim.aero import AeroParams, AeroSystem, StripGeometry, SurfaceKinematics, load_authors_surface

from conftest import rot_x, rot_z


def rectangle(chord_m, span_m, n, root_m=0.0):
    width = span_m / n
    return StripGeometry.from_centres(root_m + (np.arange(n) + 0.5) * width, np.full(n, chord_m), np.full(n, width))


def flap_and_pitch(t, freq_hz, stroke_rad, pitch_rad, phase_rad, root_m):
    """Stroke phi = (Phi/2) cos(w t) about world z and pitch theta = Theta sin(w t + phase) about the span
    (surface x, through the origin); at theta = 0 the chord points down. Exact rates and accelerations."""
    w = 2 * math.pi * freq_hz
    phi, phi_d, phi_dd = 0.5 * stroke_rad * math.cos(w * t), -0.5 * stroke_rad * w * math.sin(w * t), \
        -0.5 * stroke_rad * w * w * math.cos(w * t)
    th, th_d, th_dd = pitch_rad * math.sin(w * t + phase_rad), pitch_rad * w * math.cos(w * t + phase_rad), \
        -pitch_rad * w * w * math.sin(w * t + phase_rad)
    Rs = rot_z(phi) @ rot_x(math.pi / 2)
    z = np.array([0.0, 0.0, 1.0])
    span = Rs @ np.array([1.0, 0.0, 0.0])
    R = Rs @ rot_x(th)
    origin = rot_z(phi) @ np.array([root_m, 0.0, 0.0])
    omega = phi_d * z + th_d * span
    omega_dot = phi_dd * z + th_dd * span + th_d * np.cross(phi_d * z, span)
    v = np.cross(phi_d * z, origin)
    acc = np.cross(phi_dd * z, origin) + np.cross(phi_d * z, v)
    return origin, R, v, omega, acc, omega_dot


def batch(rows):
    o, R, v, w, a, wd = (np.stack([r[i] for r in rows])[:, None] for i in range(6))
    return SurfaceKinematics(o, R, v, w, a, wd)


def test_added_mass_has_zero_cycle_mean_for_periodic_motion():
    """Stroke plus pitch (a flip at reversal, phase-advanced): the added-mass force is m_a d/dt((u_w.n) n),
    so its mean over a period vanishes; its normal part alone (the old form) does not."""
    system = AeroSystem([rectangle(0.03, 0.10, 10, root_m=0.01)], AeroParams(), backend='numpy')
    f, n_samp = 12.0, 400
    kin = batch([flap_and_pitch(k / (n_samp * f), f, math.radians(120), math.radians(50), 0.4, 0.01)
                 for k in range(n_samp)])
    res = system.evaluate(kin)
    am = res.added_mass[:, :, :]                               # (B, M, 3)
    total = am.sum(axis=1)
    peak = np.abs(total).max()
    assert peak > 1e-3                                         # a real force, of order the weight of a small robot
    assert np.abs(total.mean(axis=0)).max() < 1e-6 * peak          # zero to sampling accuracy
    n = res.normal_axis[:, 0][:, None, :]
    normal_only = (np.einsum('bmk,bmk->bm', am, np.broadcast_to(n, am.shape))[..., None] * n).sum(axis=1)
    assert np.abs(normal_only.mean(axis=0)).max() > 1e-2 * peak    # the normal-only form rectifies


@pytest.mark.parametrize('backend', ['numpy', 'numba'])
def test_authors_convention_added_mass_has_zero_cycle_mean(backend):
    """wing_com_plus_offset, the same stroke plus pitch, the com 0.02 m aft of the hinge and 0.04 m out
    along the span: the added momentum leaves out the offset's rotation about the hinge in its flow
    as well as in its rate, so the force is still the derivative of a periodic momentum (zero mean).
    With the rotation left out of the rate only, the turning term rectified (the mean's size here)."""
    system = AeroSystem([rectangle(0.03, 0.10, 10, root_m=0.01)], AeroParams(strip_velocity='wing_com_plus_offset'),
                        backend=backend)
    f, n_samp = 12.0, 400
    g = system.geometry
    e_surface = 0.04 * g.span_axis[0] + 0.02 * g.chord_axis[0]    # 0.04 m out, 0.02 m aft of the leading edge
    kin = batch([flap_and_pitch(k / (n_samp * f), f, math.radians(120), math.radians(50), 0.4, 0.01)
                 for k in range(n_samp)])
    e = np.einsum('bsij,j->bsi', kin.R, e_surface)
    kin = kin._replace(com=kin.origin + e, v_com=kin.v + np.cross(kin.omega, e))
    res = system.evaluate(kin)
    total = res.added_mass.sum(axis=1)
    peak = np.abs(total).max()
    assert peak > 1e-3
    assert np.abs(total.mean(axis=0)).max() < 1e-6 * peak
    # the turning term with the full normal flow (the hinge rotation of the offset kept in it, its
    # rate without it) rectifies: m_a q1 omega_S (omega x n) summed over the strips has a mean
    omega_s = np.einsum('bk,bk->b', kin.omega[:, 0], res.span_axis[:, 0])
    m_a = (math.pi * AeroParams().rho_kg_m3 / 4 * g.chord ** 2 * g.width).sum()
    turning = m_a * 0.02 * omega_s[:, None] * np.cross(kin.omega[:, 0], res.normal_axis[:, 0])
    assert np.abs(turning.mean(axis=0)).max() > 1e-2 * peak


def random_kinematics(rng, n):
    R = np.stack([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(n)])
    R *= np.sign(np.linalg.det(R))[:, None, None]
    return SurfaceKinematics(rng.normal(scale=0.05, size=(n, 1, 3)), R[:, None], rng.normal(scale=3.0, size=(n, 1, 3)),
                             rng.normal(scale=80.0, size=(n, 1, 3)), rng.normal(scale=2000.0, size=(n, 1, 3)),
                             rng.normal(scale=1e5, size=(n, 1, 3)), free_flow=rng.normal(scale=2.0, size=(n, 1, 3)))


@pytest.mark.parametrize('backend', ['numpy', 'numba'])
def test_rotational_force_damps_pitch_and_ignores_accelerations(backend):
    """For any state: the rotational force's moment about the hinge never feeds the pitch motion (power
    <= 0), it follows |u_w| times the pitch rate omega . n_S, and accelerations do not change it."""
    wing = load_authors_surface('wing')
    system = AeroSystem([wing], AeroParams(), backend=backend)
    kin = random_kinematics(np.random.default_rng(3), 300)
    res = system.evaluate(kin)
    o = kin.origin[:, 0][:, None, :]
    n_s = res.span_axis[:, 0][:, None, :]
    omega_s = np.einsum('bk,bk->b', kin.omega[:, 0], res.span_axis[:, 0])[:, None]
    hinge = np.einsum('bmk,bmk->bm', np.cross(res.cop_rotational - o, res.rotational), np.broadcast_to(n_s, res.rotational.shape))
    power = hinge * omega_s
    scale = np.abs(power).max()
    assert scale > 0
    assert power.max() <= 1e-12 * scale
    speed = np.linalg.norm(res.u_w, axis=-1)
    moving = speed > 1e-3
    np.testing.assert_allclose(np.abs(res.alpha_dot[moving]), np.broadcast_to(np.abs(omega_s), speed.shape)[moving],
                               rtol=1e-9)
    still = SurfaceKinematics(kin.origin, kin.R, kin.v, kin.omega, np.zeros_like(kin.v), np.zeros_like(kin.v),
                              free_flow=kin.free_flow)
    np.testing.assert_allclose(system.evaluate(still).rotational, res.rotational, rtol=1e-12, atol=1e-15)


def test_pitching_plate_in_a_steady_stream_is_damped_by_rotational_and_added_mass_terms():
    """Leading edge held in a steady stream, the plate pitching at any angle (flow on the leading or the
    trailing edge): rotational plus added-mass moments about the hinge take energy out of the pitch."""
    system = AeroSystem([rectangle(0.04, 0.08, 8)], AeroParams(), backend='numpy')
    rows = []
    for th in np.linspace(-math.pi, math.pi, 73):
        for rate in (-30.0, 30.0):
            R = rot_x(th)
            rows.append((np.zeros(3), R, np.zeros(3), rate * R[:, 0], np.zeros(3), np.zeros(3)))
    kin = batch(rows)
    res = system.evaluate(kin, free_flow=np.broadcast_to([0.0, 4.0, 0.0], (len(rows), 1, 3)).copy())
    n_s = res.span_axis[:, 0][:, None, :]
    m = np.cross(res.cop_rotational, res.rotational) + np.cross(res.cop_added_mass, res.added_mass)
    hinge = np.einsum('bmk,bmk->b', m, np.broadcast_to(n_s, m.shape))
    power = hinge * np.einsum('bk,bk->b', kin.omega[:, 0], res.span_axis[:, 0])
    assert power.max() < 0


def _passive_run(strip_velocity, freq_hz, settle_s, average_s):
    from flap_sim.robot import robot_file
    from flap_sim.studies.core import CaseSpec
    from flap_sim.studies.harness import simulate_case
    spec = CaseSpec('review', 0, f'{freq_hz:g}Hz', str(robot_file('xwing')), strip_velocity, freq_hz,
                    settle_s=settle_s, average_s=average_s, components=True)
    return simulate_case(spec)


def test_authors_convention_does_not_blow_up_at_14_hz():
    """The X-wing, body fixed, zero bias, 14 Hz, wing_com_plus_offset: before the review the passive
    pitch ran through its stoppers and the simulation went non-finite at 0.33 s (or, with the old
    rotational rate, 5.47 N mean thrust, 21 weights). Bounded now: thrust within 4 weights (this
    convention's ~3x sum(c r^2) lifts 2.3 weights at 14 Hz), the pitch within the stoppers' reach, no
    term's peak above 3 N (the blow-up had 14 N of added mass).

    The added-mass force averages to zero over the whole cycles here too: |mean| below 2 % of its peak.
    With the offset's hinge rotation left out of the momentum's rate but kept in its turning term it
    averaged -0.245 N, 32 % of its 0.76 N peak; what remains (0.2 % here, 0.1 % with strip_point at
    19 Hz) is the explicit time stepping's (accelerations one substep old) and the settling's."""
    from flap_sim.robot import robot_file
    from flap_sim.studies.harness import robot_facts
    r = _passive_run('wing_com_plus_offset', 14.0, 0.45, round(3 / 14.0, 3))
    weight = robot_facts(str(robot_file('xwing'))).weight_N
    assert np.all(np.isfinite(r.force_N))
    assert 0.0 < r.force_N[:, 2].mean() < 4 * weight
    assert max(np.abs(p).max() for p in r.pitch_dev_rad.values()) < math.pi / 4 + 0.1
    assert max(np.abs(v).max() for v in r.components_N.values()) < 3.0
    am = r.components_N['added_mass']
    peak = np.abs(am).max()
    print(f'added mass at 14 Hz: mean {am.mean(axis=0)} N, peak {peak:.3f} N')
    assert np.abs(am.mean(axis=0)).max() < 0.02 * peak


@pytest.mark.parametrize('strip_velocity', ['strip_point', 'wing_com_plus_offset'])
def test_passive_wing_in_a_steady_stream_settles(strip_velocity):
    """The X-wing held, cranks at rest, a 3 m/s side wind switched on at t = 0: the passive wings swing to
    a new equilibrium and the aerodynamics (the only damping: the hinges have none) bring the swing to
    rest instead of pumping it up."""
    from flap_sim.robot import robot_file
    from flap_sim.studies.core import CaseSpec
    from flap_sim.studies.harness import simulate_case
    spec = CaseSpec('review', 0, 'wind', str(robot_file('xwing')), strip_velocity, 0.0, settle_s=0.002,
                    average_s=0.4, wind_world_mps=(0.0, 3.0, 0.0))
    r = simulate_case(spec)
    for joint, dev in r.pitch_dev_rad.items():
        final = dev[-50:].mean()
        first = np.abs(dev[:100] - final).max()
        last = np.abs(dev[-100:] - final).max()
        assert abs(final) > 0.05, joint                     # the wind does deflect the wing
        assert last < 1e-2 * first, (joint, first, last)
