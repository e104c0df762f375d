"""Compiled blade-element kernel (numba), the per-step path of the simulator.

Same equations as blade_element.reference_evaluate (that module's docstring states them); this
version works in each strip's 2-D chord plane: with x = u_w . c_hat, y = u_w . n (n = n_S x c_hat),
|u_w|^2 = x^2 + y^2, alpha = atan2(|y|, x), theta_dot = (x y_dot - y x_dot) / |u_w|^2,
alpha_dot = sgn(y) theta_dot, and
  lift = 1/2 rho c dr |u_w| C_L sgn(y) (x n - y c_hat), drag = 1/2 rho c dr |u_w| C_D (x c_hat + y n),
  rotational = rho c^2 C_r |u_w| theta_dot dr n, added mass = (rho pi c^2 / 4) dr y_dot n.
Tests check it against the numpy reference to ~1e-12. Compiled with cache=True: the first import on
a machine compiles (a few seconds, printed by `flap bench aero`) and stores the result in
__pycache__ (or $NUMBA_CACHE_DIR).
"""
from __future__ import annotations

import math

import numba
import numpy as np

_PI = math.pi


@numba.njit(cache=True, nogil=True)
def blade_elements(le, chord, width, start, span_ax, chord_ax,
                   rho, c_r, harm, cop_rot, cop_am, mirror_angle, authors, min_speed,
                   origin, R, v, omega, acc, omega_dot, com, v_com, flow_s, flow_m, point,
                   o_point, o_uw, o_alpha, o_alpha_dot, o_lift, o_drag, o_rot, o_am,
                   o_cop_t, o_cop_r, o_cop_a, o_force, o_moment,
                   o_force_total, o_moment_origin, o_moment_point, o_hinge, o_lift_total,
                   per_strip):
    """All arrays float64 C-contiguous; B robots, S surfaces, M strips (see AeroSystem). When
    per_strip is False only the per-surface totals (o_force_total ... o_lift_total) are written."""
    n_b = origin.shape[0]
    n_s = origin.shape[1]
    l0, l1, l2, l3, d0, d1, d2, d3 = harm[0], harm[1], harm[2], harm[3], harm[4], harm[5], harm[6], harm[7]
    half_pi = 0.5 * _PI
    for b in range(n_b):
        for s in range(n_s):
            R00 = R[b, s, 0, 0]; R01 = R[b, s, 0, 1]; R02 = R[b, s, 0, 2]
            R10 = R[b, s, 1, 0]; R11 = R[b, s, 1, 1]; R12 = R[b, s, 1, 2]
            R20 = R[b, s, 2, 0]; R21 = R[b, s, 2, 1]; R22 = R[b, s, 2, 2]
            sx = R00 * span_ax[s, 0] + R01 * span_ax[s, 1] + R02 * span_ax[s, 2]
            sy = R10 * span_ax[s, 0] + R11 * span_ax[s, 1] + R12 * span_ax[s, 2]
            sz = R20 * span_ax[s, 0] + R21 * span_ax[s, 1] + R22 * span_ax[s, 2]
            cx = R00 * chord_ax[s, 0] + R01 * chord_ax[s, 1] + R02 * chord_ax[s, 2]
            cy = R10 * chord_ax[s, 0] + R11 * chord_ax[s, 1] + R12 * chord_ax[s, 2]
            cz = R20 * chord_ax[s, 0] + R21 * chord_ax[s, 1] + R22 * chord_ax[s, 2]
            nx = sy * cz - sz * cy; ny = sz * cx - sx * cz; nz = sx * cy - sy * cx
            ox = origin[b, s, 0]; oy = origin[b, s, 1]; oz = origin[b, s, 2]
            wx = omega[b, s, 0]; wy = omega[b, s, 1]; wz = omega[b, s, 2]
            ax = acc[b, s, 0]; ay = acc[b, s, 1]; az = acc[b, s, 2]
            wdx = omega_dot[b, s, 0]; wdy = omega_dot[b, s, 1]; wdz = omega_dot[b, s, 2]
            if authors:
                vx = v_com[b, s, 0]; vy = v_com[b, s, 1]; vz = v_com[b, s, 2]
                ex = com[b, s, 0] - ox; ey = com[b, s, 1] - oy; ez = com[b, s, 2] - oz
            else:
                vx = v[b, s, 0]; vy = v[b, s, 1]; vz = v[b, s, 2]
                ex = 0.0; ey = 0.0; ez = 0.0
            fsx = flow_s[b, s, 0]; fsy = flow_s[b, s, 1]; fsz = flow_s[b, s, 2]
            # omega x c_hat and omega x n (rates of the chord and normal axes)
            wcx = wy * cz - wz * cy; wcy = wz * cx - wx * cz; wcz = wx * cy - wy * cx
            wnx = wy * nz - wz * ny; wny = wz * nx - wx * nz; wnz = wx * ny - wy * nx
            tfx = 0.0; tfy = 0.0; tfz = 0.0
            tmx = 0.0; tmy = 0.0; tmz = 0.0
            tlx = 0.0; tly = 0.0; tlz = 0.0
            for i in range(start[s], start[s + 1]):
                px = le[i, 0]; py = le[i, 1]; pz = le[i, 2]
                dx = R00 * px + R01 * py + R02 * pz
                dy = R10 * px + R11 * py + R12 * pz
                dz = R20 * px + R21 * py + R22 * pz
                # velocity of the strip point (or the authors' convention)
                pvx = vx + wy * dz - wz * dy
                pvy = vy + wz * dx - wx * dz
                pvz = vz + wx * dy - wy * dx
                qx = dx + ex; qy = dy + ey; qz = dz + ez
                wqx = wy * qz - wz * qy; wqy = wz * qx - wx * qz; wqz = wx * qy - wy * qx
                pax = ax + (wdy * qz - wdz * qy) + (wy * wqz - wz * wqy)
                pay = ay + (wdz * qx - wdx * qz) + (wz * wqx - wx * wqz)
                paz = az + (wdx * qy - wdy * qx) + (wx * wqy - wy * wqx)
                urx = fsx + flow_m[b, i, 0] - pvx
                ury = fsy + flow_m[b, i, 1] - pvy
                urz = fsz + flow_m[b, i, 2] - pvz
                x = urx * cx + ury * cy + urz * cz
                y = urx * nx + ury * ny + urz * nz
                xd = -(pax * cx + pay * cy + paz * cz) + (urx * wcx + ury * wcy + urz * wcz)
                yd = -(pax * nx + pay * ny + paz * nz) + (urx * wnx + ury * wny + urz * wnz)
                u2 = x * x + y * y
                u = math.sqrt(u2)
                c = chord[i]
                dr = width[i]
                sg = 1.0 if y >= 0.0 else -1.0
                am = 0.25 * _PI * rho * c * c * dr * yd
                if u > min_speed:
                    alpha = math.atan2(abs(y), x)
                    td = (x * yd - y * xd) / u2
                    ad = sg * td
                    if alpha > half_pi:
                        am_ = _PI - alpha
                        c_l = -(l0 + l1 * math.sin(l2 * am_ + l3))
                        c_d = d0 - d1 * math.cos(d2 * am_ + d3)
                    else:
                        c_l = l0 + l1 * math.sin(l2 * alpha + l3)
                        c_d = d0 - d1 * math.cos(d2 * alpha + d3)
                    k = 0.5 * rho * c * dr * u
                    kl = k * c_l * sg
                    kd = k * c_d
                    flc = -kl * y; fln = kl * x        # lift in (c_hat, n)
                    fdc = kd * x; fdn = kd * y         # drag in (c_hat, n)
                    frn = rho * c * c * c_r * u * td * dr
                else:
                    alpha = 0.0
                    ad = 0.0
                    flc = 0.0; fln = 0.0; fdc = 0.0; fdn = 0.0; frn = 0.0
                if mirror_angle and alpha > half_pi:
                    d_t = (_PI - alpha) / _PI
                else:
                    d_t = alpha / _PI
                # world vectors
                lx = flc * cx + fln * nx; ly = flc * cy + fln * ny; lz = flc * cz + fln * nz
                fx = lx + fdc * cx + (fdn + frn + am) * nx
                fy = ly + fdc * cy + (fdn + frn + am) * ny
                fz = lz + fdc * cz + (fdn + frn + am) * nz
                # moment about the origin: d x F + c c_hat x (d_t (L + D) + cop_rot F_r + cop_am F_a);
                # c_hat x (f_c c_hat + f_n n) = f_n n_S
                mm = c * (d_t * (fln + fdn) + cop_rot * frn + cop_am * am)
                mx = dy * fz - dz * fy + mm * sx
                my = dz * fx - dx * fz + mm * sy
                mz = dx * fy - dy * fx + mm * sz
                tfx += fx; tfy += fy; tfz += fz
                tmx += mx; tmy += my; tmz += mz
                tlx += lx; tly += ly; tlz += lz
                if per_strip:
                    o_point[b, i, 0] = ox + dx; o_point[b, i, 1] = oy + dy; o_point[b, i, 2] = oz + dz
                    o_uw[b, i, 0] = x * cx + y * nx; o_uw[b, i, 1] = x * cy + y * ny; o_uw[b, i, 2] = x * cz + y * nz
                    o_alpha[b, i] = alpha
                    o_alpha_dot[b, i] = ad
                    o_lift[b, i, 0] = lx; o_lift[b, i, 1] = ly; o_lift[b, i, 2] = lz
                    o_drag[b, i, 0] = fdc * cx + fdn * nx
                    o_drag[b, i, 1] = fdc * cy + fdn * ny
                    o_drag[b, i, 2] = fdc * cz + fdn * nz
                    o_rot[b, i, 0] = frn * nx; o_rot[b, i, 1] = frn * ny; o_rot[b, i, 2] = frn * nz
                    o_am[b, i, 0] = am * nx; o_am[b, i, 1] = am * ny; o_am[b, i, 2] = am * nz
                    kt = d_t * c; kr = cop_rot * c; ka = cop_am * c
                    o_cop_t[b, i, 0] = ox + dx + kt * cx; o_cop_t[b, i, 1] = oy + dy + kt * cy; o_cop_t[b, i, 2] = oz + dz + kt * cz
                    o_cop_r[b, i, 0] = ox + dx + kr * cx; o_cop_r[b, i, 1] = oy + dy + kr * cy; o_cop_r[b, i, 2] = oz + dz + kr * cz
                    o_cop_a[b, i, 0] = ox + dx + ka * cx; o_cop_a[b, i, 1] = oy + dy + ka * cy; o_cop_a[b, i, 2] = oz + dz + ka * cz
                    o_force[b, i, 0] = fx; o_force[b, i, 1] = fy; o_force[b, i, 2] = fz
                    o_moment[b, i, 0] = mx; o_moment[b, i, 1] = my; o_moment[b, i, 2] = mz
            o_force_total[b, s, 0] = tfx; o_force_total[b, s, 1] = tfy; o_force_total[b, s, 2] = tfz
            o_moment_origin[b, s, 0] = tmx; o_moment_origin[b, s, 1] = tmy; o_moment_origin[b, s, 2] = tmz
            o_lift_total[b, s, 0] = tlx; o_lift_total[b, s, 1] = tly; o_lift_total[b, s, 2] = tlz
            o_hinge[b, s] = tmx * sx + tmy * sy + tmz * sz
            rx = ox - point[b, s, 0]; ry = oy - point[b, s, 1]; rz = oz - point[b, s, 2]
            o_moment_point[b, s, 0] = tmx + ry * tfz - rz * tfy
            o_moment_point[b, s, 1] = tmy + rz * tfx - rx * tfz
            o_moment_point[b, s, 2] = tmz + rx * tfy - ry * tfx
