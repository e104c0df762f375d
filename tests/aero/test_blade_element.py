"""Blade-element model: closed-form lift, symmetries, signs, and the compiled kernel vs numpy."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from flap_sim.aero import (AeroParams, AeroResult, AeroSystem, BladeElementModel, Dickinson1999, StripGeometry,
                           SurfaceKinematics, load_authors_surface)

from conftest import stack, stroke_kinematics


def rectangle(chord_m, span_m, n, root_m=0.0):
    width = span_m / n
    return StripGeometry.from_centres(root_m + (np.arange(n) + 0.5) * width, np.full(n, chord_m), np.full(n, width),
                                      name=f'rect{n}')


def constant_alpha_stroke(t, freq_hz, amplitude_rad, alpha_rad):
    """phi = (Phi/2) cos(2 pi f t); the wing pitched so the relative flow meets it at alpha, leading edge first."""
    w = 2 * math.pi * freq_hz
    phi = 0.5 * amplitude_rad * math.cos(w * t)
    phi_dot = -0.5 * amplitude_rad * w * math.sin(w * t)
    phi_ddot = -0.5 * amplitude_rad * w * w * math.cos(w * t)
    # chord down (pitch 0) -> tilt the trailing edge back against the motion by (pi/2 - alpha)
    pitch = -math.copysign(0.5 * math.pi - alpha_rad, phi_dot) if phi_dot != 0 else 0.0
    return stroke_kinematics(phi, phi_dot, phi_ddot, pitch)


def mean_vertical_lift(n_strips, samples=400, backend='numba'):
    params = AeroParams(rho_kg_m3=1.225, coefficient_model='dickinson1999')
    system = AeroSystem([rectangle(0.03, 0.10, n_strips)], params, backend=backend)
    f, amp = 12.0, math.radians(120)
    kin = stack([constant_alpha_stroke(k / (samples * f), f, amp, math.radians(45)) for k in range(samples)])
    res = system.evaluate(kin)
    return res.lift_total[:, 0, 2].mean(), res


CLOSED_FORM_N = 0.0344530   # rho C_L c R^3 (pi f Phi)^2 / 12, C_L = Dickinson at 45 deg


def test_closed_form_mean_lift_converges():
    rho, c, R, f, amp = 1.225, 0.03, 0.10, 12.0, math.radians(120)
    c_l = Dickinson1999().coefficients(math.radians(45))[0]
    exact = rho * c_l * c * R ** 3 * (math.pi * f * amp) ** 2 / 12
    assert exact == pytest.approx(CLOSED_FORM_N, rel=1e-5)
    errors = {n: abs(mean_vertical_lift(n)[0] / exact - 1) for n in (5, 10, 20, 40, 80)}
    assert errors[40] < 0.005
    ns = sorted(errors)
    assert all(errors[a] > errors[b] for a, b in zip(ns, ns[1:])), errors


def test_constant_alpha_stroke_has_alpha_45_and_vertical_lift():
    _, res = mean_vertical_lift(10, samples=40)
    moving = np.linalg.norm(res.u_w, axis=-1) > 1e-6
    np.testing.assert_allclose(res.alpha[moving], math.radians(45), atol=1e-9)
    np.testing.assert_allclose(res.alpha_dot[moving], 0.0, atol=1e-6)
    lift = res.lift[moving]
    assert np.all(lift[:, 2] >= 0)
    np.testing.assert_allclose(lift[:, :2], 0.0, atol=1e-12)


def test_symmetric_stroke_has_no_mean_horizontal_force(params):
    """A left/right pair (the second wing the mirror image across the body's y-z plane) flapping a
    symmetric stroke in still air: the cycle-mean horizontal force vanishes, the lift does not.
    (One wing alone has a mean radial pull from the added mass of its tangential acceleration, which
    the pair cancels, as on the robot.)"""
    wing = load_authors_surface('wing')
    system = AeroSystem([wing, wing], params)
    f, amp, samples = 15.0, math.pi / 4, 600
    kins = []
    for k in range(samples):
        th = 2 * math.pi * k / samples
        w = 2 * math.pi * f
        phi, phi_dot, phi_ddot = 0.5 * amp * math.sin(th), 0.5 * amp * w * math.cos(th), -0.5 * amp * w * w * math.sin(th)
        pitch = -math.copysign(math.radians(40), phi_dot)        # passive-like pitch, TE lagging
        kins.append(stroke_kinematics(phi, phi_dot, phi_ddot, pitch, root_m=0.016))
    one = stack(kins)
    other = mirror_kin(one, np.diag([-1.0, 1.0, 1.0]))
    pair = SurfaceKinematics(*[np.concatenate([a, b], axis=1) if a is not None else None for a, b in zip(one, other)])
    res = system.evaluate(pair)
    total = res.force_total.sum(axis=1)
    mean = total.mean(axis=0)
    peak = np.abs(total).max()
    assert mean[2] > 0.05 * peak                       # there is lift
    assert np.all(np.abs(mean[:2]) < 1e-9 * peak), mean  # no mean horizontal force
    # the instantaneous horizontal force is large, so the cancellation is not trivial
    assert np.abs(total[:, :2]).max() > 0.5 * peak


def random_kinematics(rng, B, S):
    R = Rotation.random(B * S, random_state=rng.integers(1 << 31)).as_matrix().reshape(B, S, 3, 3)
    n = lambda scale: rng.normal(size=(B, S, 3)) * scale  # noqa: E731
    return SurfaceKinematics(n(0.1), R, n(2.0), n(60.0), n(300.0), n(3000.0), n(0.1), n(2.0))


@pytest.mark.parametrize('strip_velocity', ['strip_point', 'wing_com_plus_offset'])
@pytest.mark.parametrize('model,mirror', [('lee2016', 'chord'), ('dickinson1999', 'angle')])
def test_numba_equals_numpy(strip_velocity, model, mirror):
    rng = np.random.default_rng(7)
    p = AeroParams(strip_velocity=strip_velocity, coefficient_model=model, cop_translational_mirror=mirror)
    surfs = [load_authors_surface('wing')] * 4 + [load_authors_surface('tail_vertical'),
                                                   load_authors_surface('tail_horizontal')]
    a, b = AeroSystem(surfs, p, backend='numba'), AeroSystem(surfs, p, backend='numpy')
    kin = random_kinematics(rng, 5, 6)
    flow = rng.normal(size=(5, 6, 3))
    sflow = rng.normal(size=(5, a.n_strips, 3))
    point = rng.normal(size=(5, 6, 3))
    ra, rb = a.evaluate(kin, flow, sflow, point), b.evaluate(kin, flow, sflow, point)
    for key in AeroResult.PER_STRIP + AeroResult.PER_SURFACE:
        x, y = getattr(ra, key), getattr(rb, key)
        scale = max(np.abs(y).max(), 1e-300)
        assert np.abs(x - y).max() <= 1e-12 * scale, key
    assert np.all(ra.alpha >= 0) and np.all(ra.alpha <= math.pi)
    # totals-only path (a separately compiled, vectorised loop) gives the same totals
    fa, ma = a.force_and_moment(kin, point, flow, sflow)
    np.testing.assert_allclose(fa, ra.force_total, rtol=1e-12, atol=1e-12 * np.abs(ra.force_total).max())
    np.testing.assert_allclose(ma, ra.moment_point, rtol=1e-12, atol=1e-12 * np.abs(ra.moment_point).max())
    fb, mb = a.force_and_moment(kin, point, flow)   # no strip flow: another specialised loop
    rb2 = b.evaluate(kin, flow, None, point)
    np.testing.assert_allclose(fb, rb2.force_total, rtol=1e-12, atol=1e-12 * np.abs(rb2.force_total).max())
    np.testing.assert_allclose(mb, rb2.moment_point, rtol=1e-12, atol=1e-12 * np.abs(rb2.moment_point).max())
    np.testing.assert_allclose(ra.moment_about(point), ra.moment_point, rtol=1e-12, atol=1e-15)


def test_per_strip_parts_add_up(params):
    rng = np.random.default_rng(3)
    surfs = [load_authors_surface('wing'), load_authors_surface('tail_vertical')]
    res = AeroSystem(surfs, params).evaluate(random_kinematics(rng, 2, 2))
    np.testing.assert_allclose(res.force, res.lift + res.drag + res.rotational + res.added_mass, rtol=1e-12, atol=1e-18)
    for s, sl in enumerate([slice(0, 40), slice(40, 60)]):
        np.testing.assert_allclose(res.force_total[:, s], res.force[:, sl].sum(axis=1), rtol=1e-12, atol=1e-18)
        np.testing.assert_allclose(res.lift_total[:, s], res.lift[:, sl].sum(axis=1), rtol=1e-12, atol=1e-18)
    # moment = sum of (CoP - origin) x force part
    o = np.repeat(np.asarray(random_kinematics(np.random.default_rng(3), 2, 2).origin), [40, 20], axis=1)
    m = (np.cross(res.cop_translational - o, res.lift + res.drag) + np.cross(res.cop_rotational - o, res.rotational)
         + np.cross(res.cop_added_mass - o, res.added_mass))
    np.testing.assert_allclose(res.moment, m, rtol=1e-10, atol=1e-16)
    # lift is perpendicular to u_w, drag along it, rotational and added mass normal to the wing
    u = res.u_w / np.linalg.norm(res.u_w, axis=-1, keepdims=True)
    assert np.abs(np.einsum('...k,...k', res.lift, u)).max() < 1e-12
    assert np.abs(np.linalg.norm(np.cross(res.drag, u), axis=-1)).max() < 1e-12
    # CoP fractions along the chord
    chord = np.concatenate([surfs[0].chord_m, surfs[1].chord_m])
    d_r = np.linalg.norm(res.cop_rotational - res.point, axis=-1) / chord
    d_a = np.linalg.norm(res.cop_added_mass - res.point, axis=-1) / chord
    d_t = np.linalg.norm(res.cop_translational - res.point, axis=-1) / chord
    np.testing.assert_allclose(d_r, 0.5, rtol=1e-9)
    np.testing.assert_allclose(d_a, 9 / 16, rtol=1e-9)
    np.testing.assert_allclose(d_t, res.alpha / math.pi, rtol=1e-9)


def mirror_kin(k: SurfaceKinematics, P=np.diag([1.0, -1.0, 1.0])) -> SurfaceKinematics:
    """Mirror image by the world reflection P (default y -> -y); the surface frame is reflected across
    its x-y plane (z -> -z), which keeps the strip points, span and chord axes: R' = P R P_s."""
    Ps = np.diag([1.0, 1.0, -1.0])
    vec = lambda a: None if a is None else a @ P.T          # noqa: E731 polar vector
    pseudo = lambda a: None if a is None else -(a @ P.T)    # noqa: E731 axial vector
    return SurfaceKinematics(vec(k.origin), P @ k.R @ Ps, vec(k.v), pseudo(k.omega), vec(k.acc),
                             pseudo(k.omega_dot), vec(k.com), vec(k.v_com))


def test_left_and_right_wings_mirror(params):
    rng = np.random.default_rng(11)
    system = AeroSystem([load_authors_surface('wing')], params)
    kin = random_kinematics(rng, 8, 1)
    left, right = system.evaluate(kin), system.evaluate(mirror_kin(kin))
    P = np.diag([1.0, -1.0, 1.0])
    np.testing.assert_allclose(right.alpha, left.alpha, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(right.alpha_dot, left.alpha_dot, rtol=1e-9, atol=1e-9)
    for key in ('lift', 'drag', 'rotational', 'added_mass', 'force', 'cop_translational'):
        np.testing.assert_allclose(getattr(right, key), getattr(left, key) @ P.T, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(right.force_total, left.force_total @ P.T, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(right.moment_origin, -(left.moment_origin @ P.T), rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(right.hinge_moment, -left.hinge_moment, rtol=1e-9, atol=1e-15)


def test_rotating_the_scene_rotates_forces_and_moments(params):
    rng = np.random.default_rng(5)
    surfs = [load_authors_surface('wing'), load_authors_surface('tail_horizontal')]
    system = AeroSystem(surfs, params)
    kin = random_kinematics(rng, 4, 2)
    flow = rng.normal(size=(4, 2, 3))
    point = rng.normal(size=(4, 2, 3)) * 0.1
    Q = Rotation.random(random_state=9).as_matrix()
    r = lambda a: a @ Q.T  # noqa: E731
    kq = SurfaceKinematics(r(kin.origin), Q @ kin.R, r(kin.v), r(kin.omega), r(kin.acc), r(kin.omega_dot),
                           r(kin.com), r(kin.v_com))
    a, b = system.evaluate(kin, r(flow) @ Q, point=point), system.evaluate(kq, r(flow), point=r(point))
    for key in ('lift', 'drag', 'rotational', 'added_mass', 'force', 'moment', 'u_w', 'cop_translational'):
        np.testing.assert_allclose(getattr(b, key), r(getattr(a, key)), rtol=1e-9, atol=1e-14)
    for key in ('force_total', 'moment_origin', 'moment_point', 'lift_total'):
        np.testing.assert_allclose(getattr(b, key), r(getattr(a, key)), rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(b.hinge_moment, a.hinge_moment, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(b.alpha, a.alpha, atol=1e-9)


def test_zero_relative_velocity_gives_no_translational_force(params):
    rng = np.random.default_rng(2)
    system = AeroSystem([load_authors_surface('wing')], params)
    kin = random_kinematics(rng, 3, 1)
    point_vel = system.evaluate(kin).point  # positions; velocities: v + w x (r - o)
    vel = kin.v[:, :1] + np.cross(kin.omega[:, :1], point_vel - kin.origin[:, :1])
    res = system.evaluate(kin, strip_flow=vel)
    assert np.abs(res.u_w).max() < 1e-12
    for key in ('lift', 'drag', 'rotational'):
        assert np.abs(getattr(res, key)).max() == 0.0
    # a wing moving with the wind (no rotation, no acceleration) feels nothing at all
    still = SurfaceKinematics(kin.origin, kin.R, kin.v, np.zeros_like(kin.v))
    res = system.evaluate(still, free_flow=kin.v)
    assert np.abs(res.force_total).max() < 1e-15


def test_rotational_force_follows_pitch_rate_and_added_mass_opposes_acceleration(plain_params):
    """A plate translating at alpha 30 deg: pitching up (alpha growing) adds normal force on the side of
    the translational normal force; pitching down removes it. Accelerating normal to itself in still air
    it feels -m_a a with m_a = rho pi c^2 / 4 per unit span."""
    strip = rectangle(0.02, 0.01, 1, root_m=0.1)
    model = BladeElementModel(strip, plain_params)
    a30 = math.radians(30)
    # chord along +x world... surface chord axis -y -> world: use R so that c_hat = (cos, -sin, 0)?
    # flow comes along -x world (wing moving +x): u_w = (-U, 0, 0); leading edge first means c_hat = -x
    # rotated by alpha about the span (world z).
    R_align = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]) @ np.array([[0, 0, 1.0], [0, 1.0, 0], [-1.0, 0, 0]])
    R = Rotation.from_rotvec([0, 0, a30]).as_matrix() @ R_align
    span = R @ np.array([1.0, 0, 0])
    c_hat = R @ np.array([0, -1.0, 0])
    U = 5.0
    base = model.evaluate(np.zeros(3), R, np.array([U, 0, 0]), np.zeros(3))
    assert base.alpha[0] == pytest.approx(a30) or base.alpha[0] == pytest.approx(math.pi - a30)
    f_normal = (base.lift[0] + base.drag[0])
    n = np.cross(span, c_hat)
    side = math.copysign(1.0, f_normal @ n)
    for rate in (+20.0, -20.0):
        # pitch about the span (leading edge) so that alpha grows for rate > 0: find the sign empirically
        res = model.evaluate(np.zeros(3), R, np.array([U, 0, 0]), span * rate)
        grows = res.alpha_dot[0] > 0
        assert abs(res.alpha_dot[0]) == pytest.approx(abs(rate), rel=1e-9)
        f_r = res.rotational[0]
        expected = plain_params.rho_kg_m3 * 0.02 ** 2 * abs(rate) * U * 0.75 * math.pi * 0.01
        assert np.linalg.norm(f_r) == pytest.approx(expected, rel=1e-9)
        assert math.copysign(1.0, f_r @ n) == (side if grows else -side)
    # added mass: accelerate along the normal in still air
    acc = 40.0 * n
    res = model.evaluate(np.zeros(3), R, np.zeros(3), np.zeros(3), acc=acc)
    m_a = plain_params.rho_kg_m3 * math.pi * 0.02 ** 2 / 4 * 0.01
    np.testing.assert_allclose(res.added_mass[0], -m_a * acc, rtol=1e-12)
    res = model.evaluate(np.zeros(3), R, 3.0 * n, np.zeros(3), acc=acc)   # moving too: same force
    np.testing.assert_allclose(res.added_mass[0], -m_a * acc, rtol=1e-12)


def hinge_moment_at(model, pitch, phi_dot):
    k = stroke_kinematics(0.0, phi_dot, 0.0, pitch, root_m=0.016)
    return model.evaluate(k.origin[0], k.R[0], k.v[0], k.omega[0], k.acc[0], k.omega_dot[0]).hinge_moment[0], k


@pytest.mark.parametrize('phi_dot', [+60.0, -60.0])
def test_hinge_moment_pitches_a_spring_mounted_wing_against_the_stroke(params, phi_dot):
    """Wing hanging (chord down) in a steady stroke: the aerodynamic hinge moment turns the trailing
    edge back against the motion; with the pitch spring (k = 0.025 N m/rad) the equilibrium pitch lags
    the stroke and the wing meets the flow leading edge first (alpha < pi/2)."""
    from scipy.optimize import brentq
    wing = load_authors_surface('wing')
    model = BladeElementModel(wing, params)
    m0, k = hinge_moment_at(model, 0.0, phi_dot)
    span = k.R[0] @ np.array([1.0, 0, 0])
    te = k.R[0] @ np.array([0, -1.0, 0]) * 0.05            # trailing edge relative to the hinge
    te_vel = np.cross(m0 * span, te)                          # where the moment pushes the trailing edge
    v_te = np.cross(k.omega[0], k.origin[0] + te)       # stroke velocity there
    assert te_vel @ v_te < 0
    k_spring = 0.025
    torque = lambda p: hinge_moment_at(model, p, phi_dot)[0] - k_spring * p  # noqa: E731
    eq = brentq(torque, -math.pi / 2 + 1e-3, math.pi / 2 - 1e-3)
    assert eq * phi_dot < 0                                  # pitch sign opposite the stroke rate here
    assert 0.05 < abs(eq) < math.pi / 2
    m_eq, k = hinge_moment_at(model, eq, phi_dot)
    res = model.evaluate(k.origin[0], k.R[0], k.v[0], k.omega[0])
    assert np.all(res.alpha < math.pi / 2)
    # stable: a larger deflection brings a restoring torque
    assert torque(eq + 0.05 * math.copysign(1, eq)) * math.copysign(1, eq) < 0


def test_strip_velocity_switch_scales_lift_like_sum_c_r2(params):
    """docs/model.md section 1: the authors' convention displaces every strip by (com - hinge); for the
    authors' wing (root 0.016 m from the stroke axis, com 0.0589 m out along the span, from
    SimpleFlapper0.proto) sum(c r^2) grows about 3x, and so does the translational lift."""
    wing = load_authors_surface('wing')
    root, com_span = 0.016, 0.058942
    r = root + wing.leading_edge_m[:, 0]
    ratio_expected = np.sum(wing.chord_m * (r + com_span) ** 2) / np.sum(wing.chord_m * r ** 2)
    assert 2.7 < ratio_expected < 3.3
    lifts = {}
    for mode in ('strip_point', 'wing_com_plus_offset'):
        system = AeroSystem([wing], params.with_(strip_velocity=mode))
        kin = stroke_kinematics(0.0, 80.0, 0.0, -math.radians(45), root_m=root)
        com = kin.origin + kin.R @ np.array([com_span, 0.0, 0.0])
        v_com = kin.v + np.cross(kin.omega, com - kin.origin)
        kin = kin._replace(com=com, v_com=v_com)
        lifts[mode] = system.evaluate(kin).lift_total[0, 2]
    assert lifts['strip_point'] > 0
    assert lifts['wing_com_plus_offset'] / lifts['strip_point'] == pytest.approx(ratio_expected, rel=1e-9)


def test_authors_convention_needs_the_com():
    system = AeroSystem([load_authors_surface('wing')], AeroParams(strip_velocity='wing_com_plus_offset'))
    k = stroke_kinematics(0.0, 80.0, 0.0, 0.0)
    with pytest.raises(ValueError, match='com'):
        system.evaluate(k)


def test_bad_shapes_are_reported(params):
    system = AeroSystem([load_authors_surface('wing')] * 2, params)
    k = stroke_kinematics(0.0, 80.0, 0.0, 0.0)
    with pytest.raises(ValueError, match=r'origin has shape .*expected'):
        system.evaluate(k)


@pytest.mark.parametrize('batch', [None, 3])
def test_packed_kinematics_and_reused_buffers(params, batch):
    """Kinematics filled in place (new_kinematics) give the same result as plain arrays; with
    reuse_buffers the next call overwrites the result unless it was copied."""
    rng = np.random.default_rng(4)
    surfs = [load_authors_surface('wing'), load_authors_surface('tail_vertical')]
    system = AeroSystem(surfs, params, reuse_buffers=True)
    plain = AeroSystem(surfs, params)
    B = 1 if batch is None else batch
    kin = random_kinematics(rng, B, 2)
    if batch is None:
        kin = SurfaceKinematics(*[None if a is None else a[0] for a in kin])
    packed = system.new_kinematics(batch)
    for name in ('origin', 'R', 'v', 'omega', 'acc', 'omega_dot'):
        getattr(packed, name)[...] = getattr(kin, name)
    flow = rng.normal(size=packed.free_flow.shape)
    packed.free_flow[...] = flow
    packed.point[...] = packed.origin
    first = system.evaluate(packed)
    ref = plain.evaluate(kin, free_flow=flow)
    for key in AeroResult.PER_STRIP + AeroResult.PER_SURFACE:
        np.testing.assert_allclose(getattr(first, key), getattr(ref, key), rtol=1e-12, atol=1e-15)
    kept = first.copy()
    force_before = first.force.copy()                        # a derived array (sum of the parts)
    packed.v[...] += 1.0
    second = system.evaluate(packed)
    assert second is first                                   # same buffers, overwritten
    assert not np.allclose(kept.force_total, second.force_total)
    np.testing.assert_allclose(kept.force_total, ref.force_total, rtol=1e-12, atol=1e-15)
    assert not np.allclose(second.force, force_before)       # derived arrays follow the new values
    np.testing.assert_allclose(second.force, second.lift + second.drag + second.rotational + second.added_mass)


def test_bench_prints_the_machine_readable_last_line(capsys):
    """`flap bench aero` runs (a short run; its timings are not asserted) and ends with the line
    other tools parse."""
    import re
    from flap_tools.bench.sim import aero_main
    assert aero_main(['--quick', '--repeats', '1', '--batch', '8']) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert re.fullmatch(r'aero_us_per_robot_step=\d+\.\d+ batched8_us_per_robot_step=\d+\.\d+', lines[-1])
    assert any('numpy reference' in ln for ln in lines) and any('speed-up' in ln for ln in lines)


@pytest.mark.parametrize('backend', ['numba', 'numpy'])
def test_angle_of_attack_over_the_whole_range(plain_params, backend):
    """alpha from the kernel's branch-free atan2 matches the geometric angle from 0 to pi, including
    the octant edges where the polynomial switches branches."""
    strip = rectangle(0.02, 0.01, 1, root_m=0.0)
    model = BladeElementModel(strip, plain_params, backend=backend)
    c_hat, n = np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, -1.0])     # surface = world here
    angles = np.concatenate([[0.0, 1e-12, 1e-6, math.pi / 8, math.pi / 4, 3 * math.pi / 8, math.pi / 2,
                              5 * math.pi / 8, 3 * math.pi / 4, math.pi - 1e-6, math.pi],
                             np.linspace(0.0, math.pi, 97)])
    for sign in (1.0, -1.0):
        for a in angles:
            flow = 3.0 * (math.cos(a) * c_hat + sign * math.sin(a) * n)
            res = model.evaluate(np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3), free_flow=flow)
            assert res.alpha[0] == pytest.approx(a, abs=2e-15), (a, sign)


@pytest.mark.parametrize('freq_hz,expected_n', [(11.0, 0.12), (15.0, 0.23), (17.0, 0.29)])
def test_model_md_upper_bound_on_translational_lift(params, freq_hz, expected_n):
    """docs/model.md section 1, estimate (1): every strip of the authors' wing at the ideal alpha = 45 deg
    (Lee C_L = 1.878), root 0.016 m from the stroke axis, pi/4 peak-to-peak: four wings lift 0.12 N at
    11 Hz, 0.23 N at 15 Hz, 0.29 N at 17 Hz."""
    system = AeroSystem([load_authors_surface('wing')], params)
    amp, n = math.pi / 4, 200
    kins = []
    for k in range(n):
        w = 2 * math.pi * freq_hz
        th = 2 * math.pi * (k + 0.5) / n
        phi, phi_dot, phi_ddot = amp / 2 * math.cos(th), -amp / 2 * w * math.sin(th), -amp / 2 * w * w * math.cos(th)
        kins.append(stroke_kinematics(phi, phi_dot, phi_ddot, -math.copysign(math.pi / 4, phi_dot), root_m=0.016))
    lift = 4 * system.evaluate(stack(kins)).lift_total[:, 0, 2].mean()
    assert lift == pytest.approx(expected_n, abs=0.005)
