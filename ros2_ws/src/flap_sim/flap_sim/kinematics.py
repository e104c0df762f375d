"""Compiled per-step helpers between MuJoCo's data arrays and the aerodynamics (numba).

MuJoCo conventions used here: cvel[b] = [omega, v] of body b at the centre of mass of its kinematic
tree (subtree_com[rootid[b]]), world orientation; cacc[b] (filled by mj_rnePostConstraint) is the
matching spatial acceleration [omega_dot, a] with the world's acceleration set to -gravity, so the
classical acceleration of a point p is a + omega_dot x r + omega x v_p + gravity, r = p - c.
"""
from __future__ import annotations

import math
from typing import NamedTuple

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
def free_flow(wind, wake_of_surface, wake_u, out):
    """out (1, S, 3) = wind (3,) + for receiving surfaces (wake_of_surface[s] >= 0) their wake
    group's delayed induced velocity wake_u[g] (m/s, world)."""
    for s in range(out.shape[1]):
        g = wake_of_surface[s]
        for j in range(3):
            out[0, s, j] = wind[j] + (wake_u[g, j] if g >= 0 else 0.0)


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
def state_check(qpos, qvel, qa, va, p0, max_speed, max_rate, max_dist, held):
    """0: fine; 1: a non-finite qpos/qvel entry; 2: the root's speed (m/s), body rate (rad/s) or
    distance from p0 (m) beyond its bound (not checked when the root is held)."""
    for i in range(qpos.shape[0]):
        if not np.isfinite(qpos[i]):
            return 1
    for i in range(qvel.shape[0]):
        if not np.isfinite(qvel[i]):
            return 1
    if held:
        return 0
    sp = math.sqrt(qvel[va] ** 2 + qvel[va + 1] ** 2 + qvel[va + 2] ** 2)
    rt = math.sqrt(qvel[va + 3] ** 2 + qvel[va + 4] ** 2 + qvel[va + 5] ** 2)
    ds = math.sqrt((qpos[qa] - p0[0]) ** 2 + (qpos[qa + 1] - p0[1]) ** 2 + (qpos[qa + 2] - p0[2]) ** 2)
    if sp > max_speed or rt > max_rate or ds > max_dist:
        return 2
    return 0


@numba.njit(cache=True, nogil=True)
def induced_velocity(lift, rho, s_d, out):
    """flap_sim.aero.InducedFlow.velocity compiled: u_i = -L_hat sqrt(|L| / (2 rho S_d)) (m/s, world)."""
    mag = math.sqrt(lift[0] * lift[0] + lift[1] * lift[1] + lift[2] * lift[2])
    if mag > 0.0:
        sp = math.sqrt(mag / (2.0 * rho * s_d))
        for j in range(3):
            out[j] = -lift[j] / mag * sp
    else:
        out[0] = 0.0; out[1] = 0.0; out[2] = 0.0


@numba.njit(cache=True, nogil=True)
def wake_step(u_hist, speed_hist, state, u_i, freq_hz, dt_s, distance_m, capacity_s, out_u):
    """One step of flap_sim.aero.WakeDelay (push(u_i, freq_hz) then delayed()), compiled for the
    simulator's hot path; tests/sim/test_wake.py checks it against WakeDelay sample by sample.

    u_hist (n_cap, 3), speed_hist (n_cap,): ring buffers; state (2,) int64: [head, count];
    out_u (3,): the delayed induced velocity (zero when the delay exceeds the capacity or the
    recorded history). Returns the delay (s; inf when the cycle-mean induced speed is zero)."""
    n_cap = u_hist.shape[0]
    head = (state[0] + 1) % n_cap
    state[0] = head
    state[1] += 1
    count = state[1]
    u_hist[head, 0] = u_i[0]; u_hist[head, 1] = u_i[1]; u_hist[head, 2] = u_i[2]
    speed_hist[head] = math.sqrt(u_i[0] * u_i[0] + u_i[1] * u_i[1] + u_i[2] * u_i[2])
    avail = count if count < n_cap else n_cap
    if freq_hz > 0.0 and np.isfinite(freq_hz):
        n = int(np.rint(1.0 / (freq_hz * dt_s)))
    else:
        n = 1
    if n < 1:
        n = 1
    if n > avail:
        n = avail
    total = 0.0
    for k in range(n):
        total += speed_hist[(head - k) % n_cap]
    mean = total / n
    out_u[0] = 0.0; out_u[1] = 0.0; out_u[2] = 0.0
    if not mean > 0.0:
        return math.inf
    delay = distance_m / mean
    recorded_s = (avail - 1) * dt_s
    if not (np.isfinite(delay) and delay <= capacity_s and delay <= recorded_s):
        return delay
    steps = delay / dt_s
    k0 = int(math.floor(steps))
    frac = steps - k0
    k1 = k0 + 1
    if k1 > avail - 1:
        k1 = avail - 1
    i0 = (head - k0) % n_cap
    i1 = (head - k1) % n_cap
    for j in range(3):
        out_u[j] = (1.0 - frac) * u_hist[i0, j] + frac * u_hist[i1, j]
    return delay


class Wake(NamedTuple):
    """Wake state of the receiving surfaces' groups (one group per distance from the wings, G >= 0).

    producers (P,): surfaces whose translational lift makes the induced flow; surface_group (S,):
    each surface's group (-1: it receives none); induced (3,): u_i produced at the last step
    (world, m/s); u_hist (G, n, 3), speed_hist (G, n), ring (G, 2) [head, count]: the groups'
    histories (wake_step); distance (G,) m; delay (G,) s (inf: no induced flow there yet);
    u (max(G, 1), 3): the delayed induced velocity each group sees now; rho (kg/m^3), s_d (m^2):
    the induced-flow model's; capacity_s: the history's length; on: producers and groups exist."""
    producers: np.ndarray
    surface_group: np.ndarray
    induced: np.ndarray
    u_hist: np.ndarray
    speed_hist: np.ndarray
    ring: np.ndarray
    distance: np.ndarray
    delay: np.ndarray
    u: np.ndarray
    rho: float
    s_d: float
    capacity_s: float
    on: bool


@numba.njit(cache=True)
def update_wake(wake, lift, freq_hz, dt):
    """Once per simulator step: the producers' translational lift (lift (S, 3), world, N) -> the
    induced velocity -> every group's history and delayed velocity (flap_sim.aero.WakeDelay)."""
    if not wake.on:
        return
    p0 = wake.producers[0]
    lx = lift[p0, 0]; ly = lift[p0, 1]; lz = lift[p0, 2]
    for k in range(1, wake.producers.shape[0]):
        p = wake.producers[k]
        lx += lift[p, 0]; ly += lift[p, 1]; lz += lift[p, 2]
    total = np.empty(3)
    total[0] = lx; total[1] = ly; total[2] = lz
    induced_velocity(total, wake.rho, wake.s_d, wake.induced)
    for g in range(wake.distance.shape[0]):
        wake.delay[g] = wake_step(wake.u_hist[g], wake.speed_hist[g], wake.ring[g], wake.induced, freq_hz, dt,
                                  wake.distance[g], wake.capacity_s, wake.u[g])


@numba.njit(cache=True)
def wrench_totals(F, M0, origin, com, Rs, Fb, Mb, tot):
    """The wrench messages' arithmetic (messages.SimOutputs wrenches, numpy's operations in their
    order): tot[:3] = sum of F (S, 3), tot[3:] = sum of M0 + (origin - com) x F; Fb, Mb = each
    surface's F and M0 in its body frame (R_s^T F_s; Rs (S, 3, 3) world-from-body)."""
    S = F.shape[0]
    for s in range(S):
        rx = origin[s, 0] - com[0]; ry = origin[s, 1] - com[1]; rz = origin[s, 2] - com[2]
        m0 = M0[s, 0] + (ry * F[s, 2] - rz * F[s, 1])
        m1 = M0[s, 1] + (rz * F[s, 0] - rx * F[s, 2])
        m2 = M0[s, 2] + (rx * F[s, 1] - ry * F[s, 0])
        if s == 0:
            tot[0] = F[s, 0]; tot[1] = F[s, 1]; tot[2] = F[s, 2]; tot[3] = m0; tot[4] = m1; tot[5] = m2
        else:
            tot[0] += F[s, 0]; tot[1] += F[s, 1]; tot[2] += F[s, 2]; tot[3] += m0; tot[4] += m1; tot[5] += m2
        for i in range(3):
            Fb[s, i] = (Rs[s, 0, i] * F[s, 0] + Rs[s, 1, i] * F[s, 1]) + Rs[s, 2, i] * F[s, 2]
            Mb[s, i] = (Rs[s, 0, i] * M0[s, 0] + Rs[s, 1, i] * M0[s, 1]) + Rs[s, 2, i] * M0[s, 2]
