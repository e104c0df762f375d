"""Compiled blade-element kernel (numba), the per-step path of the simulator.

Same equations as blade_element.reference_evaluate (that module's docstring states them), evaluated
in each surface's own orthonormal basis (e0 = span axis n_S, e1 = chord axis c_hat, e2 = normal
n = n_S x c_hat, all turned to world by R). Every per-surface vector (omega, free flow, accelerations)
is projected once per surface; per strip, with d the strip point in that basis:
  u_r = (U_inf - v) - omega x d,  x = u_r . c_hat,  y = u_r . n,  z = u_r . n_S
  a_d = a + (omega_dot x) d + (omega x)(omega x) d   (the point's acceleration; du_r/dt = -a_d)
  y_dot = -a_d . n + omega_c z - omega_S x   (omega_S, omega_c, omega_n: omega's span/chord/normal parts)
  |u_w|^2 = x^2 + y^2, alpha = atan2(|y|, x), theta_dot = -omega_S (the plate's pitch rate; see
  blade_element.py for why the flow-direction rate is left out), alpha_dot = sgn(y) theta_dot,
  lift = 1/2 rho c dr |u_w| C_L sgn(y) (x n - y c_hat), drag = 1/2 rho c dr |u_w| C_D (x c_hat + y n),
  rotational = rho c^2 C_r |u_w| theta_dot dr n,
  added mass = (rho pi c^2 / 4) dr d/dt(y n) = (rho pi c^2 / 4) dr (y_dot n + y (omega_c n_S - omega_S c_hat)),
  moment about the origin = d x F + c (d_t (L + D)_n + d_r F_r + d_a F_a,n) n_S - c d_a F_a,S n (the
  added mass's chordwise part acts along the chord line: no hinge moment).
For the Lee form (C_L = A_L sin 2alpha, C_D = C_D0 + A_D (1 - cos 2alpha)) sin 2alpha and cos 2alpha
come from x, y without trigonometric calls, and alpha = atan2(|y|, x) is a branch-free polynomial
(Chebyshev fit, ~7e-16 rad) so that LLVM vectorises the strip loop (numba has no vector libm here).
The strip loop is compiled once per case (Lee form or not, per-strip outputs or not, strip flow or
not: _make_surface_strips) with the flags as constants; per-strip outputs pass through a scratch
block of constant row length CHUNK (then copied out), which lets LLVM prove the 24 output rows apart.
fastmath is limited to reassociation (vectorised sums) and fused multiply-add. Tests check the kernel
against the numpy reference to ~1e-12. Compiled with cache=True: the first use on a machine compiles
(about 10 s of CPU; `flap bench aero` prints the load time) and stores the result in __pycache__ (or
$NUMBA_CACHE_DIR).

Packed layouts (see system.py): kinematics (B, S, KIN_COLS), per-strip output (B, STRIP_COLS, M),
per-surface output (B, S, SURF_COLS).
"""
from __future__ import annotations

import math

import numba
import numpy as np

_PI = math.pi
_TAN_PI_8 = math.tan(math.pi / 8)


def _atan_coefficients(degree: int = 10) -> np.ndarray:
    """Monomial coefficients in u = t^2 of atan(t)/t on |t| <= tan(pi/8), from a Chebyshev
    interpolant (max error ~7e-16 rad): a branch-free atan the compiler can vectorise (no SVML)."""
    from numpy.polynomial import Chebyshev, Polynomial
    u_max = _TAN_PI_8 ** 2

    def f(u):
        r = np.sqrt(np.maximum(u, 1e-300))
        return np.where(u > 0, np.arctan(r) / r, 1.0)
    cheb = Chebyshev.interpolate(f, degree, domain=[0.0, u_max])
    return np.ascontiguousarray(cheb.convert(kind=Polynomial, domain=[-1, 1], window=[-1, 1]).coef)


ATAN_COEFFS = _atan_coefficients()
N_ATAN = len(ATAN_COEFFS)


def pack_parameters(prm: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """The kernel's `par` array: scalar parameters, atan coefficients, surface axes (S, 3, 3)."""
    return np.ascontiguousarray(np.concatenate([prm, ATAN_COEFFS, np.asarray(axes, dtype=float).ravel()]))


# kinematics columns
K_ORIGIN, K_R, K_V, K_OMEGA, K_ACC, K_OMEGA_DOT, K_COM, K_V_COM, K_FLOW, K_POINT = 0, 3, 12, 15, 18, 21, 24, 27, 30, 33
KIN_COLS = 36
# per-strip output columns (centres of pressure and the summed force are derived from these, lazily)
S_POINT, S_UW, S_ALPHA, S_ALPHA_DOT, S_D_T, S_LIFT, S_DRAG, S_ROT, S_AM, S_MOMENT = 0, 3, 6, 7, 8, 9, 12, 15, 18, 21
STRIP_COLS = 24
# per-surface output columns (world basis vectors of each surface included)
T_FORCE, T_MOMENT_ORIGIN, T_MOMENT_POINT, T_HINGE, T_LIFT, T_SPAN, T_CHORD, T_NORMAL = 0, 3, 6, 9, 10, 13, 16, 19
SURF_COLS = 22
# scalar parameters
P_RHO, P_C_R, P_HARM, P_COP_R, P_COP_A, P_MIN_SPEED = 0, 1, 2, 10, 11, 12
PARAM_COLS = 13
# flags (bits of the kernel's `flags` argument)
F_LEE, F_MIRROR_ANGLE, F_AUTHORS, F_STRIP_FLOW, F_POINT, F_PER_STRIP = 1, 2, 4, 8, 16, 32
# strips per inner block (a surface with more strips is done in blocks)
CHUNK = 64


def _make_surface_strips(has_strip_flow, per_strip, lee_form):
    """A compiled loop over the strips lo:hi of one surface of one robot, specialised for the given
    flags (compile-time constants, so LLVM vectorises the Lee-form loops): per-strip outputs into o
    (STRIP_COLS, M) if per_strip, and returns the sums (force c/n, lift c/n, moment in the surface
    basis). sc: the surface's scalars (see blade_elements). The loop body is written out in full
    (no helper calls) so that LLVM sees one straight-line body of selects it can vectorise."""

    @numba.njit(error_model='numpy', fastmath={'reassoc', 'contract'})
    def surface_strips(lo, hi, pbT, chord, width, fm, mirror_angle, o, loc, sc, co):
        (U0, U1, U2, w0, w1, w2, a1, a2, K10, K11, K12, K20, K21, K22, sx, sy, sz, cx, cy, cz,
         nx, ny, nz, ox, oy, oz, rho, c_r, cop_r, cop_a, min2, l0, l1, l2, l3, d0, d1, d2, d3, yo) = sc
        tfc = 0.0; tfn = 0.0; tfs = 0.0; tlc = 0.0; tln = 0.0
        tm0 = 0.0; tm1 = 0.0; tm2 = 0.0
        for c0 in range(lo, hi, CHUNK):
            c1 = min(c0 + CHUNK, hi)
            for i in range(c0, c1):
                j = i - c0
                p0 = pbT[0, i]; p1 = pbT[1, i]; p2 = pbT[2, i]
                if has_strip_flow:
                    fx = fm[i, 0]; fy = fm[i, 1]; fz = fm[i, 2]
                    f0 = fx * sx + fy * sy + fz * sz
                    f1 = fx * cx + fy * cy + fz * cz
                    f2 = fx * nx + fy * ny + fz * nz
                else:
                    f0 = 0.0; f1 = 0.0; f2 = 0.0
                # relative flow at the strip point d = (p0, p1, p2) (surface basis) and its rate
                z = U0 - (w1 * p2 - w2 * p1) + f0
                x = U1 - (w2 * p0 - w0 * p2) + f1
                y = U2 - (w0 * p1 - w1 * p0) + f2
                # (the chordwise rate x_dot is not needed: the rotational force uses the pitch rate)
                pa2 = a2 + K20 * p0 + K21 * p1 + K22 * p2
                yd = -pa2 + w1 * z - w0 * x
                c = chord[i]
                dr = width[i]
                u2 = x * x + y * y
                moving = u2 > min2
                u2s = u2 if moving else 1.0
                u = math.sqrt(u2s)
                inv = 1.0 / u2s
                ay = abs(y)
                sg = 1.0 if y >= 0.0 else -1.0
                # alpha = atan2(|y|, x) in [0, pi], branch-free (selects only, so the loop vectorises)
                ax = abs(x)
                big = max(ay, ax)
                small = min(ay, ax)
                t = small / (big if big > 0.0 else 1.0)
                red = t > _TAN_PI_8
                tr = (t - 1.0) / (t + 1.0)
                t2 = tr if red else t
                uu = t2 * t2
                h = co[10]
                h = h * uu + co[9]
                h = h * uu + co[8]
                h = h * uu + co[7]
                h = h * uu + co[6]
                h = h * uu + co[5]
                h = h * uu + co[4]
                h = h * uu + co[3]
                h = h * uu + co[2]
                h = h * uu + co[1]
                h = h * uu + co[0]
                r = t2 * h + (0.25 * _PI if red else 0.0)
                r_swap = 0.5 * _PI - r
                r = r_swap if ay > ax else r
                r_neg = _PI - r
                alpha = r_neg if x < 0.0 else r
                if lee_form:
                    # C_L = l1 sin 2alpha, C_D = d0 - d1 cos 2alpha from x, y (symmetric about pi/2 already)
                    c_l = l1 * 2.0 * ay * x * inv
                    c_d = d0 - d1 * (x * x - y * y) * inv
                else:
                    mirrored = alpha > 0.5 * _PI
                    am_ = _PI - alpha if mirrored else alpha
                    c_l = l0 + l1 * math.sin(l2 * am_ + l3)
                    c_l = -c_l if mirrored else c_l
                    c_d = d0 - d1 * math.cos(d2 * am_ + d3)
                # rotational force: the plate's own pitch rate relative to the flow, -omega . n_S (body
                # rotation included, flow-direction changes from the point's acceleration excluded)
                td = -w0
                q = 0.5 * rho * c * dr * u
                kl = q * c_l * sg
                kd = q * c_d
                fmv = 1.0 if moving else 0.0
                flc = -kl * y * fmv
                fln = kl * x * fmv
                fdc = kd * x * fmv
                fdn = kd * y * fmv
                frn = rho * c * c * c_r * u * td * dr * fmv
                am = 0.25 * _PI * rho * c * c * dr * yd
                # the added momentum's direction turns with the plate: d n/dt = omega x n = w1 n_S - w0 c_hat
                # (yo: the authors' convention's hinge-rotation part of y, left out of the momentum)
                ya = y + yo
                amc = -0.25 * _PI * rho * c * c * dr * ya * w0
                ams = 0.25 * _PI * rho * c * c * dr * ya * w1
                alpha = alpha if moving else 0.0
                td = td if moving else 0.0
                ad = sg * td
                flip = mirror_angle & (alpha > 0.5 * _PI)       # bitwise: a select, not a branch
                d_t = ((_PI - alpha) if flip else alpha) * (1.0 / _PI)
                f_c = flc + fdc + amc
                f_n = fln + fdn + frn + am
                m0 = p1 * f_n - p2 * f_c + c * (d_t * (fln + fdn) + cop_r * frn + cop_a * am)
                m1 = -p0 * f_n + p2 * ams
                m2 = p0 * f_c - (p1 + cop_a * c) * ams
                tfc += f_c; tfn += f_n; tfs += ams; tlc += flc; tln += fln
                tm0 += m0; tm1 += m1; tm2 += m2
                if per_strip:
                    dx = p0 * sx + p1 * cx + p2 * nx
                    dy = p0 * sy + p1 * cy + p2 * ny
                    dz = p0 * sz + p1 * cz + p2 * nz
                    loc[0 * CHUNK + j] = ox + dx; loc[1 * CHUNK + j] = oy + dy; loc[2 * CHUNK + j] = oz + dz
                    loc[3 * CHUNK + j] = x * cx + y * nx; loc[4 * CHUNK + j] = x * cy + y * ny; loc[5 * CHUNK + j] = x * cz + y * nz
                    loc[6 * CHUNK + j] = alpha
                    loc[7 * CHUNK + j] = ad
                    loc[8 * CHUNK + j] = d_t
                    loc[9 * CHUNK + j] = flc * cx + fln * nx; loc[10 * CHUNK + j] = flc * cy + fln * ny; loc[11 * CHUNK + j] = flc * cz + fln * nz
                    loc[12 * CHUNK + j] = fdc * cx + fdn * nx; loc[13 * CHUNK + j] = fdc * cy + fdn * ny; loc[14 * CHUNK + j] = fdc * cz + fdn * nz
                    loc[15 * CHUNK + j] = frn * nx; loc[16 * CHUNK + j] = frn * ny; loc[17 * CHUNK + j] = frn * nz
                    loc[18 * CHUNK + j] = am * nx + amc * cx + ams * sx
                    loc[19 * CHUNK + j] = am * ny + amc * cy + ams * sy
                    loc[20 * CHUNK + j] = am * nz + amc * cz + ams * sz
                    loc[21 * CHUNK + j] = m0 * sx + m1 * cx + m2 * nx
                    loc[22 * CHUNK + j] = m0 * sy + m1 * cy + m2 * ny
                    loc[23 * CHUNK + j] = m0 * sz + m1 * cz + m2 * nz
            if per_strip:
                # per-strip rows go through a scratch block of constant row length CHUNK (LLVM proves
                # the rows apart and vectorises the loop above), then are copied out
                for kk in range(STRIP_COLS):
                    for i in range(c0, c1):
                        o[kk, i] = loc[kk * CHUNK + i - c0]
        return tfc, tfn, tfs, tlc, tln, tm0, tm1, tm2

    return surface_strips


# (lee_form, per_strip, has_strip_flow) -> specialised loop
_S_LEE_PS_NF = _make_surface_strips(False, True, True)
_S_LEE_PS_SF = _make_surface_strips(True, True, True)
_S_LEE_TO_NF = _make_surface_strips(False, False, True)
_S_LEE_TO_SF = _make_surface_strips(True, False, True)
_S_GEN_PS_NF = _make_surface_strips(False, True, False)
_S_GEN_PS_SF = _make_surface_strips(True, True, False)
_S_GEN_TO_NF = _make_surface_strips(False, False, False)
_S_GEN_TO_SF = _make_surface_strips(True, False, False)


@numba.njit(cache=True, nogil=True, error_model='numpy', fastmath={'reassoc', 'contract'})
def blade_elements(pbT, chord, width, start, par, flags, kin, flow_m, out_strip, out_surf):
    """pbT (3, M): strip points in their surface basis (span, chord, normal components); chord, width
    (M,); start (S + 1,); par: PARAM_COLS parameters, then the ATAN_COEFFS, then per surface the
    (3, 3) rows span, chord, normal axis in the surface frame (pack_parameters); flags: F_* bits;
    kin (B, S, KIN_COLS); flow_m (B, M, 3) used with F_STRIP_FLOW; point column used with F_POINT
    (else the origin); out_strip (B, STRIP_COLS, M) written with F_PER_STRIP; out_surf (B, S, SURF_COLS).
    (Few arguments: the call overhead grows with their number.)
    fastmath: only reassociation (vectorised sums over strips) and fused multiply-add."""
    n_b = kin.shape[0]
    n_s = kin.shape[1]
    prm = par[:PARAM_COLS]
    co = par[PARAM_COLS:PARAM_COLS + N_ATAN]
    axes = par[PARAM_COLS + N_ATAN:PARAM_COLS + N_ATAN + 9 * n_s].reshape((n_s, 3, 3))
    lee_form = (flags & F_LEE) != 0
    mirror_angle = (flags & F_MIRROR_ANGLE) != 0
    authors = (flags & F_AUTHORS) != 0
    has_strip_flow = (flags & F_STRIP_FLOW) != 0
    point_given = (flags & F_POINT) != 0
    per_strip = (flags & F_PER_STRIP) != 0
    rho = prm[P_RHO]
    c_r = prm[P_C_R]
    l0 = prm[P_HARM]; l1 = prm[P_HARM + 1]; l2 = prm[P_HARM + 2]; l3 = prm[P_HARM + 3]
    d0 = prm[P_HARM + 4]; d1 = prm[P_HARM + 5]; d2 = prm[P_HARM + 6]; d3 = prm[P_HARM + 7]
    cop_r = prm[P_COP_R]
    cop_a = prm[P_COP_A]
    min2 = prm[P_MIN_SPEED] * prm[P_MIN_SPEED]
    loc = np.empty(STRIP_COLS * CHUNK if per_strip else 1)
    for b in range(n_b):
        fm = flow_m[b if has_strip_flow else 0]
        o = out_strip[b if per_strip else 0]
        for s in range(n_s):
            k = kin[b, s]
            # world basis vectors e0 = n_S, e1 = c_hat, e2 = n (R times the surface axes)
            e = axes[s]
            sx = k[3] * e[0, 0] + k[4] * e[0, 1] + k[5] * e[0, 2]
            sy = k[6] * e[0, 0] + k[7] * e[0, 1] + k[8] * e[0, 2]
            sz = k[9] * e[0, 0] + k[10] * e[0, 1] + k[11] * e[0, 2]
            cx = k[3] * e[1, 0] + k[4] * e[1, 1] + k[5] * e[1, 2]
            cy = k[6] * e[1, 0] + k[7] * e[1, 1] + k[8] * e[1, 2]
            cz = k[9] * e[1, 0] + k[10] * e[1, 1] + k[11] * e[1, 2]
            nx = sy * cz - sz * cy; ny = sz * cx - sx * cz; nz = sx * cy - sy * cx
            ox = k[0]; oy = k[1]; oz = k[2]
            if authors:
                vx = k[27]; vy = k[28]; vz = k[29]
                ex = k[24] - ox; ey = k[25] - oy; ez = k[26] - oz
            else:
                vx = k[12]; vy = k[13]; vz = k[14]
                ex = 0.0; ey = 0.0; ez = 0.0
            # project per-surface vectors on the basis
            ux = k[30] - vx; uy = k[31] - vy; uz = k[32] - vz
            U0 = ux * sx + uy * sy + uz * sz; U1 = ux * cx + uy * cy + uz * cz; U2 = ux * nx + uy * ny + uz * nz
            w0 = k[15] * sx + k[16] * sy + k[17] * sz
            w1 = k[15] * cx + k[16] * cy + k[17] * cz
            w2 = k[15] * nx + k[16] * ny + k[17] * nz
            g0 = k[21] * sx + k[22] * sy + k[23] * sz
            g1 = k[21] * cx + k[22] * cy + k[23] * cz
            g2 = k[21] * nx + k[22] * ny + k[23] * nz
            a1 = k[18] * cx + k[19] * cy + k[20] * cz
            a2 = k[18] * nx + k[19] * ny + k[20] * nz
            # K = [omega_dot]x + [omega]x [omega]x, rows 1 (chord) and 2 (normal)
            K10 = g2 + w1 * w0; K11 = -(w0 * w0 + w2 * w2); K12 = -g0 + w1 * w2
            K20 = -g1 + w2 * w0; K21 = g0 + w2 * w1; K22 = -(w0 * w0 + w1 * w1)
            if authors:
                # the com offset's acceleration without the span (hinge) part g0 of omega_dot: an explicit
                # added-inertia loop otherwise (blade_element.py's docstring)
                q0 = ex * sx + ey * sy + ez * sz; q1 = ex * cx + ey * cy + ez * cz; q2 = ex * nx + ey * ny + ez * nz
                a1 += K10 * q0 + K11 * q1 + (w1 * w2) * q2
                a2 += K20 * q0 + (w2 * w1) * q1 + K22 * q2
                # the normal flow the added momentum carries leaves out the same hinge rotation of the
                # offset (w0 q1): its rate above is then that flow's exact derivative, so the added-mass
                # force is the derivative of a periodic momentum (zero cycle mean)
                yo = w0 * q1
            else:
                yo = 0.0
            lo = start[s]
            hi = start[s + 1]
            # (a tuple: CPython passes calls with more than 30 arguments as *args, which numba cannot inline)
            sc = (U0, U1, U2, w0, w1, w2, a1, a2, K10, K11, K12, K20, K21, K22, sx, sy, sz, cx, cy, cz,
                  nx, ny, nz, ox, oy, oz, rho, c_r, cop_r, cop_a, min2, l0, l1, l2, l3, d0, d1, d2, d3, yo)
            # one specialised loop per case
            if lee_form:
                if per_strip:
                    if has_strip_flow:
                        t = _S_LEE_PS_SF(lo, hi, pbT, chord, width, fm, mirror_angle, o, loc, sc, co)
                    else:
                        t = _S_LEE_PS_NF(lo, hi, pbT, chord, width, fm, mirror_angle, o, loc, sc, co)
                elif has_strip_flow:
                    t = _S_LEE_TO_SF(lo, hi, pbT, chord, width, fm, mirror_angle, o, loc, sc, co)
                else:
                    t = _S_LEE_TO_NF(lo, hi, pbT, chord, width, fm, mirror_angle, o, loc, sc, co)
            elif per_strip:
                if has_strip_flow:
                    t = _S_GEN_PS_SF(lo, hi, pbT, chord, width, fm, mirror_angle, o, loc, sc, co)
                else:
                    t = _S_GEN_PS_NF(lo, hi, pbT, chord, width, fm, mirror_angle, o, loc, sc, co)
            elif has_strip_flow:
                t = _S_GEN_TO_SF(lo, hi, pbT, chord, width, fm, mirror_angle, o, loc, sc, co)
            else:
                t = _S_GEN_TO_NF(lo, hi, pbT, chord, width, fm, mirror_angle, o, loc, sc, co)
            tfc, tfn, tfs, tlc, tln, tm0, tm1, tm2 = t
            r = out_surf[b, s]
            Fx = tfc * cx + tfn * nx + tfs * sx; Fy = tfc * cy + tfn * ny + tfs * sy; Fz = tfc * cz + tfn * nz + tfs * sz
            Mx = tm0 * sx + tm1 * cx + tm2 * nx
            My = tm0 * sy + tm1 * cy + tm2 * ny
            Mz = tm0 * sz + tm1 * cz + tm2 * nz
            r[0] = Fx; r[1] = Fy; r[2] = Fz
            r[3] = Mx; r[4] = My; r[5] = Mz
            if point_given:
                qx = ox - k[33]; qy = oy - k[34]; qz = oz - k[35]
                r[6] = Mx + qy * Fz - qz * Fy
                r[7] = My + qz * Fx - qx * Fz
                r[8] = Mz + qx * Fy - qy * Fx
            else:
                r[6] = Mx; r[7] = My; r[8] = Mz
            r[9] = tm0
            r[10] = tlc * cx + tln * nx; r[11] = tlc * cy + tln * ny; r[12] = tlc * cz + tln * nz
            r[13] = sx; r[14] = sy; r[15] = sz
            r[16] = cx; r[17] = cy; r[18] = cz
            r[19] = nx; r[20] = ny; r[21] = nz
