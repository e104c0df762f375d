"""Compiled blade-element kernel (numba), the per-step path of the simulator.

Same equations as blade_element.reference_evaluate (that module's docstring states them), evaluated
in each surface's own orthonormal basis (e0 = span axis n_S, e1 = chord axis c_hat, e2 = normal
n = n_S x c_hat, all turned to world by R). Every per-surface vector (omega, free flow, accelerations)
is projected once per surface; per strip, with d the strip point in that basis:
  u_r = (U_inf - v) - omega x d,  x = u_r . c_hat,  y = u_r . n,  z = u_r . n_S
  a_d = a + (omega_dot x) d + (omega x)(omega x) d   (the point's acceleration; du_r/dt = -a_d)
  x_dot = -a_d . c_hat - omega_n z + omega_S y,  y_dot = -a_d . n + omega_c z - omega_S x
  |u_w|^2 = x^2 + y^2, alpha = atan2(|y|, x), theta_dot = (x y_dot - y x_dot) / |u_w|^2,
  alpha_dot = sgn(y) theta_dot,
  lift = 1/2 rho c dr |u_w| C_L sgn(y) (x n - y c_hat), drag = 1/2 rho c dr |u_w| C_D (x c_hat + y n),
  rotational = rho c^2 C_r |u_w| theta_dot dr n, added mass = (rho pi c^2 / 4) dr y_dot n,
  moment about the origin = d x F + c (d_t (L + D)_n + d_r F_r + d_a F_a) n_S.
For the Lee form (C_L = A_L sin 2alpha, C_D = C_D0 + A_D (1 - cos 2alpha)) sin 2alpha and cos 2alpha
come from x, y without trigonometric calls. Tests check the kernel against the numpy reference to
~1e-12. Compiled with cache=True: the first use on a machine compiles (seconds; `flap bench aero`
prints it) and stores the result in __pycache__ (or $NUMBA_CACHE_DIR).

Packed layouts (see system.py): kinematics (B, S, KIN_COLS), per-strip output (B, M, STRIP_COLS),
per-surface output (B, S, SURF_COLS).
"""
from __future__ import annotations

import math

import numba

_PI = math.pi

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


@numba.njit(cache=True, nogil=True, error_model='numpy')
def blade_elements(pb, chord, width, start, axes, prm, lee_form, mirror_angle, authors,
                   kin, flow_m, has_strip_flow, point_given, out_strip, out_surf, per_strip):
    """pb (M, 3): strip points in their surface basis (span, chord, normal components); chord, width
    (M,); start (S + 1,); axes (S, 3, 3): rows = span, chord, normal axis in the surface frame;
    prm (PARAM_COLS,); kin (B, S, KIN_COLS); flow_m (B, M, 3) used if has_strip_flow; point column
    used if point_given (else the origin); out_strip (B, M, STRIP_COLS) written if per_strip;
    out_surf (B, S, SURF_COLS)."""
    n_b = kin.shape[0]
    n_s = kin.shape[1]
    rho = prm[P_RHO]
    c_r = prm[P_C_R]
    l0 = prm[P_HARM]; l1 = prm[P_HARM + 1]; l2 = prm[P_HARM + 2]; l3 = prm[P_HARM + 3]
    d0 = prm[P_HARM + 4]; d1 = prm[P_HARM + 5]; d2 = prm[P_HARM + 6]; d3 = prm[P_HARM + 7]
    cop_r = prm[P_COP_R]
    cop_a = prm[P_COP_A]
    min2 = prm[P_MIN_SPEED] * prm[P_MIN_SPEED]
    half_pi = 0.5 * _PI
    inv_pi = 1.0 / _PI
    for b in range(n_b):
        for s in range(n_s):
            k = kin[b, s]
            # world basis vectors e0 = n_S, e1 = c_hat, e2 = n (columns of R times surface axes)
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
                q0 = ex * sx + ey * sy + ez * sz; q1 = ex * cx + ey * cy + ez * cz; q2 = ex * nx + ey * ny + ez * nz
                a1 += K10 * q0 + K11 * q1 + K12 * q2
                a2 += K20 * q0 + K21 * q1 + K22 * q2
            tfc = 0.0; tfn = 0.0; tlc = 0.0; tln = 0.0
            tm0 = 0.0; tm1 = 0.0; tm2 = 0.0
            for i in range(start[s], start[s + 1]):
                p0 = pb[i, 0]; p1 = pb[i, 1]; p2 = pb[i, 2]
                z = U0 - (w1 * p2 - w2 * p1)
                x = U1 - (w2 * p0 - w0 * p2)
                y = U2 - (w0 * p1 - w1 * p0)
                if has_strip_flow:
                    fx = flow_m[b, i, 0]; fy = flow_m[b, i, 1]; fz = flow_m[b, i, 2]
                    z += fx * sx + fy * sy + fz * sz
                    x += fx * cx + fy * cy + fz * cz
                    y += fx * nx + fy * ny + fz * nz
                pa1 = a1 + K10 * p0 + K11 * p1 + K12 * p2
                pa2 = a2 + K20 * p0 + K21 * p1 + K22 * p2
                xd = -pa1 - w2 * z + w0 * y
                yd = -pa2 + w1 * z - w0 * x
                c = chord[i]
                dr = width[i]
                sg = 1.0 if y >= 0.0 else -1.0
                u2 = x * x + y * y
                am = 0.25 * _PI * rho * c * c * dr * yd
                if u2 > min2:
                    u = math.sqrt(u2)
                    inv_u2 = 1.0 / u2
                    ay = abs(y)
                    alpha = math.atan2(ay, x)
                    td = (x * yd - y * xd) * inv_u2
                    if lee_form:
                        # sin 2alpha = 2|y|x/u^2, cos 2alpha = (x^2 - y^2)/u^2 (already symmetric about pi/2)
                        c_l = l1 * 2.0 * ay * x * inv_u2
                        c_d = d0 - d1 * (x * x - y * y) * inv_u2
                    elif alpha > half_pi:
                        am_ = _PI - alpha
                        c_l = -(l0 + l1 * math.sin(l2 * am_ + l3))
                        c_d = d0 - d1 * math.cos(d2 * am_ + d3)
                    else:
                        c_l = l0 + l1 * math.sin(l2 * alpha + l3)
                        c_d = d0 - d1 * math.cos(d2 * alpha + d3)
                    q = 0.5 * rho * c * dr * u
                    kl = q * c_l * sg
                    kd = q * c_d
                    flc = -kl * y; fln = kl * x        # lift in (c_hat, n)
                    fdc = kd * x; fdn = kd * y         # drag in (c_hat, n)
                    frn = rho * c * c * c_r * u * td * dr
                    if mirror_angle and alpha > half_pi:
                        d_t = (_PI - alpha) * inv_pi
                    else:
                        d_t = alpha * inv_pi
                else:
                    alpha = 0.0
                    td = 0.0
                    flc = 0.0; fln = 0.0; fdc = 0.0; fdn = 0.0; frn = 0.0
                    d_t = 0.0
                f_c = flc + fdc
                f_n = fln + fdn + frn + am
                m0 = p1 * f_n - p2 * f_c + c * (d_t * (fln + fdn) + cop_r * frn + cop_a * am)
                m1 = -p0 * f_n
                m2 = p0 * f_c
                tfc += f_c; tfn += f_n; tlc += flc; tln += fln
                tm0 += m0; tm1 += m1; tm2 += m2
                if per_strip:
                    o = out_strip[b, i]
                    dx = p0 * sx + p1 * cx + p2 * nx
                    dy = p0 * sy + p1 * cy + p2 * ny
                    dz = p0 * sz + p1 * cz + p2 * nz
                    o[0] = ox + dx; o[1] = oy + dy; o[2] = oz + dz
                    o[3] = x * cx + y * nx; o[4] = x * cy + y * ny; o[5] = x * cz + y * nz
                    o[6] = alpha
                    o[7] = sg * td
                    o[8] = d_t
                    o[9] = flc * cx + fln * nx; o[10] = flc * cy + fln * ny; o[11] = flc * cz + fln * nz
                    o[12] = fdc * cx + fdn * nx; o[13] = fdc * cy + fdn * ny; o[14] = fdc * cz + fdn * nz
                    o[15] = frn * nx; o[16] = frn * ny; o[17] = frn * nz
                    o[18] = am * nx; o[19] = am * ny; o[20] = am * nz
                    o[21] = m0 * sx + m1 * cx + m2 * nx
                    o[22] = m0 * sy + m1 * cy + m2 * ny
                    o[23] = m0 * sz + m1 * cz + m2 * nz
            r = out_surf[b, s]
            Fx = tfc * cx + tfn * nx; Fy = tfc * cy + tfn * ny; Fz = tfc * cz + tfn * nz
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
