"""Compiled per-step helpers between MuJoCo's data arrays and the aerodynamics (numba).

MuJoCo conventions used here: cvel[b] = [omega, v] of body b at the centre of mass of its kinematic
tree (subtree_com[rootid[b]]), world orientation; cacc[b] (filled by mj_rnePostConstraint) is the
matching spatial acceleration [omega_dot, a] with the world's acceleration set to -gravity, so the
classical acceleration of a point p is a + omega_dot x r + omega x v_p + gravity, r = p - c.
"""
from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def surface_kinematics(xmat, xipos, cvel, cacc, subtree_com, site_xpos, rootid, surf_body, surf_site, gravity,
                       o_origin, o_R, o_v, o_omega, o_acc, o_omega_dot, o_com, o_v_com, o_point, with_acc):
    """Fill the (1, S, ...) kinematics of every surface frame (origin = its site, axes = its body's).

    o_point (the moment reference) = the body's centre of mass, where the wrench is applied.
    with_acc: also fill o_acc (classical acceleration of the origin) and o_omega_dot from cacc; call
    it so right after mj_rnePostConstraint, while positions, velocities and cacc describe the same
    state (a fast pitch acceleration would otherwise leak into the origin's acceleration)."""
    for s in range(surf_body.shape[0]):
        b = surf_body[s]
        c = subtree_com[rootid[b]]
        wx = cvel[b, 0]; wy = cvel[b, 1]; wz = cvel[b, 2]
        vx = cvel[b, 3]; vy = cvel[b, 4]; vz = cvel[b, 5]
        ax = cacc[b, 0]; ay = cacc[b, 1]; az = cacc[b, 2]
        lx = cacc[b, 3]; ly = cacc[b, 4]; lz = cacc[b, 5]
        for i in range(3):
            for j in range(3):
                o_R[0, s, i, j] = xmat[b, 3 * i + j]
        # the surface origin and the body com
        for which in range(2):
            if which == 0:
                px = site_xpos[surf_site[s], 0]; py = site_xpos[surf_site[s], 1]; pz = site_xpos[surf_site[s], 2]
            else:
                px = xipos[b, 0]; py = xipos[b, 1]; pz = xipos[b, 2]
            rx = px - c[0]; ry = py - c[1]; rz = pz - c[2]
            pvx = vx + wy * rz - wz * ry
            pvy = vy + wz * rx - wx * rz
            pvz = vz + wx * ry - wy * rx
            if which == 0:
                o_origin[0, s, 0] = px; o_origin[0, s, 1] = py; o_origin[0, s, 2] = pz
                o_v[0, s, 0] = pvx; o_v[0, s, 1] = pvy; o_v[0, s, 2] = pvz
                if not with_acc:
                    continue
                o_acc[0, s, 0] = lx + (ay * rz - az * ry) + (wy * pvz - wz * pvy) + gravity[0]
                o_acc[0, s, 1] = ly + (az * rx - ax * rz) + (wz * pvx - wx * pvz) + gravity[1]
                o_acc[0, s, 2] = lz + (ax * ry - ay * rx) + (wx * pvy - wy * pvx) + gravity[2]
            else:
                o_com[0, s, 0] = px; o_com[0, s, 1] = py; o_com[0, s, 2] = pz
                o_point[0, s, 0] = px; o_point[0, s, 1] = py; o_point[0, s, 2] = pz
                o_v_com[0, s, 0] = pvx; o_v_com[0, s, 1] = pvy; o_v_com[0, s, 2] = pvz
        o_omega[0, s, 0] = wx; o_omega[0, s, 1] = wy; o_omega[0, s, 2] = wz
        if with_acc:
            o_omega_dot[0, s, 0] = ax; o_omega_dot[0, s, 1] = ay; o_omega_dot[0, s, 2] = az


@numba.njit(cache=True, nogil=True)
def apply_surface_wrenches(force_total, moment_point, surf_body, bodies, xfrc):
    """xfrc_applied rows of `bodies` = sum of their surfaces' force and moment about the body com."""
    for k in range(bodies.shape[0]):
        for j in range(6):
            xfrc[bodies[k], j] = 0.0
    for s in range(surf_body.shape[0]):
        b = surf_body[s]
        for j in range(3):
            xfrc[b, j] += force_total[0, s, j]
            xfrc[b, 3 + j] += moment_point[0, s, j]


@numba.njit(cache=True, nogil=True)
def all_finite(a):
    for i in range(a.shape[0]):
        if not np.isfinite(a[i]):
            return False
    return True
