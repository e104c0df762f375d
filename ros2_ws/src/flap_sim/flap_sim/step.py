"""The simulator's step: its substeps and the wake update, compiled (one numba call that calls
mj_step1 / mj_step2 / mj_rnePostConstraint through their C addresses) and as reference Python.

Per substep: the drives' controls, mj_step1, surface kinematics, free flow, the blade-element kernel,
the wrenches, mj_step2, the drives' advance, the cranks' prescribed accelerations,
mj_rnePostConstraint and the accelerations' kinematics; then, once per step, the wake. Both
versions run these operations in this order on the same state (drives.Drives, kinematics.Wake,
MuJoCo's arrays); tests/sim/test_simulator.py checks they give the same state bit for bit. The
reference step is the one fixed-body mode uses (the root is written between substeps).
"""
from __future__ import annotations

import time

import mujoco
import numba
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

from .aero.kernel import blade_elements
from .drives import advance_drives, apply_drives, prescribed_accelerations
from .kinematics import apply_surface_wrenches, free_flow, surface_kinematics, update_wake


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
        libs = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), 'libmujoco.so*')))
        if not libs:
            raise RuntimeError('flap_sim: libmujoco.so not found next to the mujoco module')
        lib = ctypes.CDLL(libs[-1])
        _MJ_FUNCTIONS = np.array([ctypes.cast(getattr(lib, n), ctypes.c_void_p).value
                                  for n in ('mj_step1', 'mj_step2', 'mj_rnePostConstraint')], dtype=np.int64)
    return _MJ_FUNCTIONS


@numba.njit(cache=True)
def simulator_step(fns, m_addr, d_addr, n_sub, strip_from, sub_dt, mj, kin_out, acc_out, mjv, wind, flow_out,
                   wrench_bodies, k_tot, k_strip, drives, wake, dt):
    """One simulator step of `n_sub` MuJoCo substeps (the module's order), then the wake update.

    fns: mujoco_functions(); mj: the MuJoCo views of surface_kinematics (xmat .. gravity); kin_out /
    acc_out: its outputs (origin, R, v, omega, acc, omega_dot, com, v_com, point) for the aero input
    and for the accelerations; mjv: (ctrl, qacc, xfrc_applied, qpos_spring, jnt_range); k_tot /
    k_strip: the kernel's arguments (AeroSystem.kernel_call), k_strip's per-strip one from substep
    strip_from on; drives: drives.Drives; wake: kinematics.Wake. Returns 1 when the kernel of the
    last substep was the per-strip one."""
    (xmat, xipos, cvel, cacc, subtree_com, site_xpos, rootid, surf_body, surf_site, gravity) = mj
    (ko, kR, kv, kw, ka, kwd, kc, kvc, kp) = kin_out
    (ao, aR, av, aw, aa, awd, ac, avc, ap) = acc_out
    (ctrl, qacc, xfrc, qpos_spring, jnt_range) = mjv
    last_strip = 0
    for i in range(n_sub):
        apply_drives(drives, ctrl, qpos_spring, jnt_range)
        _mj_call(fns[0], m_addr, d_addr)
        surface_kinematics(xmat, xipos, cvel, cacc, subtree_com, site_xpos, rootid, surf_body, surf_site, gravity,
                           ko, kR, kv, kw, ka, kwd, kc, kvc, kp, False)
        free_flow(wind, wake.surface_group, wake.u, flow_out)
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
        advance_drives(drives, sub_dt)
        prescribed_accelerations(drives, qacc)
        _mj_call(fns[2], m_addr, d_addr)
        surface_kinematics(xmat, xipos, cvel, cacc, subtree_com, site_xpos, rootid, surf_body, surf_site, gravity,
                           ao, aR, av, aw, ka, kwd, ac, avc, ap, True)
    out_surf = k_strip[9] if last_strip else k_tot[9]
    f = drives.cranks.freq.value[0] if drives.cranks.phi.shape[0] > 0 else 0.0
    update_wake(wake, out_surf[0, :, 10:13], f, dt)
    return last_strip


class CompiledStep:
    """simulator_step bound to one simulator's arrays (MuJoCo's views are fixed for the model's life).
    MuJoCo's C functions are called directly: a MuJoCo fatal error (mju_error, e.g. its stack
    overflowing) then ends the process instead of raising mujoco.FatalError; warnings (bad state,
    contacts) go to the same handler as the Python calls'."""

    def __init__(self, sim):
        m, d, sf = sim.model, sim.data, sim.surfaces
        self._k_tot, self._res_tot = sim.aero_system.kernel_call(sim.kinematics, per_strip=False)
        self._k_strip, self._res_strip = sim.aero_system.kernel_call(sim.kinematics, per_strip=True)
        self._head = (mujoco_functions(), m._address, d._address, sim.substeps)
        self._mid = (sim.sub_dt_s, sf.mj_views, sf.kin_out, sf.acc_out,
                     (d.ctrl, d.qacc, d.xfrc_applied, m.qpos_spring, m.jnt_range))
        self.wind = np.zeros(3)             # the same array every call (see _entry)
        self._tail = (self.wind, sim.kinematics.free_flow, sf.wrench_bodies, self._k_tot, self._k_strip,
                      sim.drives, sim.wake, sim.dt_s)
        self._fn = None

    def __call__(self, wind, strip_from: int):
        """Run one step (per-strip kernel from substep strip_from on); returns the last AeroResult."""
        self.wind[:] = wind
        fns, m_addr, d_addr, n = self._head
        fn = self._fn or self._entry(fns, m_addr, d_addr, n, strip_from, *self._mid, *self._tail)
        last_strip = fn(fns, m_addr, d_addr, n, strip_from, *self._mid, *self._tail)
        for res in (self._res_strip, self._res_tot):
            if res._derived:
                res._overwritten()
        return self._res_strip if last_strip else self._res_tot

    def _entry(self, *args):
        """simulator_step's compiled entry point for these argument types (skips numba's type
        dispatch, a few us per call with ~90 arrays; every argument is the same object or type each
        call), else the dispatcher itself."""
        fn = simulator_step
        try:
            sig = tuple(simulator_step.typeof_pyval(a) for a in args)
            simulator_step.compile(sig)          # loads the cached code (or compiles it); runs nothing
            cres = simulator_step.overloads.get(sig)
            if cres is not None:
                fn = cres.entry_point
        except Exception:                        # numba internals changed: keep the dispatcher
            fn = simulator_step
        self._fn = fn
        return fn


def reference_step(sim, want_strips: bool, timing: dict | None = None):
    """The step in Python (MuJoCo through its Python bindings, the compiled parts called one by one);
    fixed-body mode holds the root between substeps. timing: add the wall time of 'drives',
    'mujoco', 'aero' and 'wake' (s). Returns the last AeroResult."""
    m, d, dr, sf = sim.model, sim.data, sim.drives, sim.surfaces
    ctrl, qacc = d.ctrl, d.qacc
    pc = time.perf_counter if timing is not None else None
    res = None
    for i in range(sim.substeps):
        t1 = pc() if pc else 0.0
        apply_drives(dr, ctrl, m.qpos_spring, m.jnt_range)
        if sim.fixed_body:
            sim.hold_root(sim.time_s + i * sim.sub_dt_s)
        t2 = pc() if pc else 0.0
        mujoco.mj_step1(m, d)
        t3 = pc() if pc else 0.0
        surface_kinematics(*sf.mj_views, *sf.kin_out, False)
        free_flow(sim.wind, sim.wake.surface_group, sim.wake.u, sim.kinematics.free_flow)
        res = sim.aero_system.evaluate(sim.kinematics, per_strip=(want_strips and i == sim.substeps - 1)
                                       or sim.record_strips)
        apply_surface_wrenches(res.force_total, res.moment_point, sf.surf_body, sf.wrench_bodies, d.xfrc_applied)
        t4 = pc() if pc else 0.0
        mujoco.mj_step2(m, d)
        t5 = pc() if pc else 0.0
        advance_drives(dr, sim.sub_dt_s)
        t6 = pc() if pc else 0.0
        prescribed_accelerations(dr, qacc)
        mujoco.mj_rnePostConstraint(m, d)
        surface_kinematics(*sf.mj_views, *sf.acc_out, True)
        if pc:
            t7 = pc()
            timing['drives'] += (t2 - t1) + (t6 - t5)
            timing['mujoco'] += (t3 - t2) + (t5 - t4)
            timing['aero'] += (t4 - t3) + (t7 - t6)
    t8 = pc() if pc else 0.0
    update_wake(sim.wake, res.lift_total[0], sim.crank_frequency_hz, sim.dt_s)
    if pc:
        timing['wake'] += pc() - t8
    return res
