"""Compiled per-step helpers between MuJoCo's data arrays and the aerodynamics (numba).

MuJoCo conventions used here: cvel[b] = [omega, v] of body b at the centre of mass of its kinematic
tree (subtree_com[rootid[b]]), world orientation; cacc[b] (filled by mj_rnePostConstraint) is the
matching spatial acceleration [omega_dot, a] with the world's acceleration set to -gravity, so the
classical acceleration of a point p is a + omega_dot x r + omega x v_p + gravity, r = p - c.
"""
from __future__ import annotations

import math

import numba
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

from .aero.kernel import blade_elements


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


# ---------------------------------------------------------------- the whole simulator step, compiled
# MuJoCo's C functions are called from compiled code through their addresses (an integer argument,
# so the compiled step can be cached: no address is baked into it). mujoco_functions() gives them.
@intrinsic
def _mj_call(typingctx, fn, m, d):
    """fn(m, d) for a C function `void fn(const mjModel*, mjData*)`; fn, m, d: integer addresses."""
    if not (isinstance(fn, types.Integer) and isinstance(m, types.Integer) and isinstance(d, types.Integer)):
        return None
    sig = types.void(fn, m, d)

    def codegen(context, builder, signature, args):
        vp = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [vp, vp])
        f = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(f, [builder.inttoptr(args[1], vp), builder.inttoptr(args[2], vp)])
        return context.get_dummy_value()
    return sig, codegen


_MJ_FUNCTIONS = None


def mujoco_functions() -> np.ndarray:
    """int64 addresses of mj_step1, mj_step2, mj_rnePostConstraint in the libmujoco the mujoco module
    has loaded (dlopen of the same file returns that library, so its warning handler is the one
    flap_sim installs)."""
    global _MJ_FUNCTIONS
    if _MJ_FUNCTIONS is None:
        import ctypes
        import glob
        import os

        import mujoco
        libs = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), 'libmujoco.so*')))
        if not libs:
            raise RuntimeError('flap_sim: libmujoco.so not found next to the mujoco module')
        lib = ctypes.CDLL(libs[-1])
        _MJ_FUNCTIONS = np.array([ctypes.cast(getattr(lib, n), ctypes.c_void_p).value
                                  for n in ('mj_step1', 'mj_step2', 'mj_rnePostConstraint')], dtype=np.int64)
    return _MJ_FUNCTIONS


@numba.njit(cache=True)
def _slew_step(st, i, target, dt):
    """drives.SlewLimiter.step on row i of st = [value, max_rate, low, high, rate] (same operations)."""
    low = st[i, 2]
    high = st[i, 3]
    t = low if low > target else target          # min(max(target, low), high) as Python evaluates it
    t = high if high < t else t
    delta = t - st[i, 0]
    if st[i, 1] > 0.0:
        lim = st[i, 1] * dt
        if delta > lim:
            delta = lim
        elif delta < -lim:
            delta = -lim
    st[i, 0] += delta
    st[i, 4] = delta / dt


@numba.njit(cache=True)
def _crank_step(ck, cf, c, cmd, dt):
    """drives.CrankKinematics.step on crank c: ck rows [A, mean, theta, phi, phi_dot, phi_ddot],
    cf rows its frequency limiter (see _slew_step). Same operations in the same order."""
    _slew_step(cf, c, cmd, dt)
    two_pi = 2.0 * math.pi
    ck[c, 2] = (ck[c, 2] + two_pi * cf[c, 0] * dt) % two_pi
    a = ck[c, 0]
    s = math.sin(ck[c, 2])
    co = math.cos(ck[c, 2])
    ck[c, 3] = a * s + ck[c, 1]
    w = two_pi * cf[c, 0]
    ck[c, 4] = a * co * w
    ck[c, 5] = (-a) * s * w * w + a * co * 2.0 * math.pi * cf[c, 4]


@numba.njit(cache=True)
def _apply_drives(ctrl, qpos_spring, jnt_range, ck, crank_ff, cj_crank, cj_act, cj_sign, cj_off,
                  sv, sv_act, sv_pos, sv_ff, sv_last, h_servo, h_sign, h_stop, h_qadr, h_jnt):
    """Simulator._apply_drives on the drive arrays."""
    for k in range(cj_crank.shape[0]):
        c = cj_crank[k]
        target = ck[c, 3] + crank_ff[c] * ck[c, 4]
        ctrl[cj_act[k]] = cj_sign[k] * target + cj_off[k]
    for i in range(sv.shape[0]):
        if sv_act[i] >= 0:
            ctrl[sv_act[i]] = sv[i, 0] + sv_ff[i] * sv[i, 4] if sv_pos[i] else sv[i, 0]
    for i in range(sv.shape[0]):
        v = sv[i, 0]
        if v != sv_last[i]:                 # move springs and stoppers only when the bias moved
            sv_last[i] = v
            for k in range(h_servo.shape[0]):
                if h_servo[k] == i:
                    b = h_sign[k] * v
                    qpos_spring[h_qadr[k]] = b
                    jnt_range[h_jnt[k], 0] = b - h_stop[k]
                    jnt_range[h_jnt[k], 1] = b + h_stop[k]


@numba.njit(cache=True)
def simulator_step(fns, m_addr, d_addr, n_sub, strip_from, sub_dt, mj, kin_out, acc_out, ctrl, qacc, xfrc,
                   qpos_spring, jnt_range, wind, wake_of_surface, wake_u, flow_out, wrench_bodies, k_tot, k_strip,
                   drives, wake, dt):
    """One simulator step of `n_sub` MuJoCo substeps, the operations of Simulator._step_python in
    its order: per substep the drives' controls, mj_step1, surface kinematics, free flow, the
    blade-element kernel (k_strip's per-strip outputs from substep strip_from on, else k_tot's
    totals), the wrenches, mj_step2, the drives' advance, the cranks' prescribed accelerations,
    mj_rnePostConstraint and the accelerations' kinematics; then the wake update.

    fns: mujoco_functions(); mj: the MuJoCo views of surface_kinematics (xmat .. gravity); kin_out /
    acc_out: its outputs (origin, R, v, omega, acc, omega_dot, com, v_com, point) for the aero input
    and for the accelerations; k_tot / k_strip: the kernel's arguments (AeroSystem.kernel_call);
    drives: (crank state ck, crank frequency limiters cf, crank commands, crank ff, crank joints'
    crank / actuator / dof / sign / offset, servo limiters, commands, actuator, position flag, ff,
    last bias, hinges' servo / sign / stop / qpos address / joint id); wake: (producers, rho, S_d,
    induced out (3,), ring buffers (G, n, 3), speeds (G, n), states (G, 2), distances (G,),
    capacity s, delays out (G,), wake on (bool)). Returns 1 when the kernel of the last substep
    was the per-strip one."""
    (xmat, xipos, cvel, cacc, subtree_com, site_xpos, rootid, surf_body, surf_site, gravity) = mj
    (ko, kR, kv, kw, ka, kwd, kc, kvc, kp) = kin_out
    (ao, aR, av, aw, aa, awd, ac, avc, ap) = acc_out
    (ck, cf, c_cmd, c_ff, cj_crank, cj_act, cj_vadr, cj_sign, cj_off,
     sv, s_cmd, sv_act, sv_pos, sv_ff, sv_last, h_servo, h_sign, h_stop, h_qadr, h_jnt) = drives
    last_strip = 0
    for i in range(n_sub):
        _apply_drives(ctrl, qpos_spring, jnt_range, ck, c_ff, cj_crank, cj_act, cj_sign, cj_off,
                      sv, sv_act, sv_pos, sv_ff, sv_last, h_servo, h_sign, h_stop, h_qadr, h_jnt)
        _mj_call(fns[0], m_addr, d_addr)
        surface_kinematics(xmat, xipos, cvel, cacc, subtree_com, site_xpos, rootid, surf_body, surf_site, gravity,
                           ko, kR, kv, kw, ka, kwd, kc, kvc, kp, False)
        free_flow(wind, wake_of_surface, wake_u, flow_out)
        if i >= strip_from:
            blade_elements(k_strip[0], k_strip[1], k_strip[2], k_strip[3], k_strip[4], k_strip[5], k_strip[6],
                           k_strip[7], k_strip[8], k_strip[9])
            apply_surface_wrenches(k_strip[9][:, :, 0:3], k_strip[9][:, :, 6:9], surf_body, wrench_bodies, xfrc)
            last_strip = 1
        else:
            blade_elements(k_tot[0], k_tot[1], k_tot[2], k_tot[3], k_tot[4], k_tot[5], k_tot[6], k_tot[7],
                           k_tot[8], k_tot[9])
            apply_surface_wrenches(k_tot[9][:, :, 0:3], k_tot[9][:, :, 6:9], surf_body, wrench_bodies, xfrc)
            last_strip = 0
        _mj_call(fns[1], m_addr, d_addr)
        # Simulator._advance_drives
        for c in range(ck.shape[0]):
            _crank_step(ck, cf, c, c_cmd[c], sub_dt)
        for s in range(sv.shape[0]):
            target = s_cmd[s]
            lo = sv[s, 2]
            hi = sv[s, 3]
            t = lo if lo > target else target
            t = hi if hi < t else t
            if sv[s, 4] != 0.0 or sv[s, 0] != t:    # a servo at rest on its target stays there
                _slew_step(sv, s, target, sub_dt)
        # Simulator._accelerations
        for k in range(cj_crank.shape[0]):
            qacc[cj_vadr[k]] = cj_sign[k] * ck[cj_crank[k], 5]
        _mj_call(fns[2], m_addr, d_addr)
        surface_kinematics(xmat, xipos, cvel, cacc, subtree_com, site_xpos, rootid, surf_body, surf_site, gravity,
                           ao, aR, av, aw, ka, kwd, ac, avc, ap, True)
    # Simulator._update_wake
    (producers, rho, s_d, induced, u_hist, speed_hist, states, distances, capacity, delays, wake_on) = wake
    if wake_on:
        out_surf = k_strip[9] if last_strip else k_tot[9]
        p0 = producers[0]
        lx = out_surf[0, p0, 10]; ly = out_surf[0, p0, 11]; lz = out_surf[0, p0, 12]
        for k in range(1, producers.shape[0]):
            p = producers[k]
            lx += out_surf[0, p, 10]; ly += out_surf[0, p, 11]; lz += out_surf[0, p, 12]
        lift = np.empty(3)
        lift[0] = lx; lift[1] = ly; lift[2] = lz
        induced_velocity(lift, rho, s_d, induced)
        f = cf[0, 0] if cf.shape[0] > 0 else 0.0
        for g in range(distances.shape[0]):
            delays[g] = wake_step(u_hist[g], speed_hist[g], states[g], induced, f, dt, distances[g], capacity,
                                  wake_u[g])
    return last_strip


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
