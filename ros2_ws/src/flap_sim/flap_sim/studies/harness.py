"""The studies' link to the simulator: one CaseSpec -> one fixed-body Simulator run -> CaseResult.

The case runs as a scenario (built here as a dict, checked by flap_sim.scenario): body held fixed
upright at the start pose (the simulator's fixed-body mode), ground and sensor noise off, wind =
the case's free flow, every crank commanded to the case frequency from the start, wing biases and
rudder set from the start. After settle_s the averaging window (whole cycles) is recorded each step:

- stroke_rad: each crank's stroke phi (rad);
- pitch_dev_rad: each passive hinge's angle minus its spring equilibrium (the bias), rad;
- force_N / torque_Nm: total aerodynamic force on the robot and its moment about the robot's centre
  of mass (whole multibody, instantaneous), both in the body frame (FLU);
- surface_force_N: each surface's aerodynamic force, body frame;
- induced_mps: the induced velocity the wings produce (world, m/s); delay_s: the wake delay (s) of
  the receiving surfaces (nan without any, or before the wake reaches them).
"""
from __future__ import annotations

import math
import time
from functools import lru_cache

import mujoco
import numpy as np

from flap_msgs_py.contract import JOINT_RUDDER, JOINT_WING_BIAS_LEFT, JOINT_WING_BIAS_RIGHT

from ..robot import RobotDescription, load_robot
from .context import RobotFacts
from .core import CaseResult, CaseSpec


# blade-element force terms (AeroResult per-strip arrays) summed into the split the trim reports
COMPONENTS = {'translational': ('lift', 'drag'), 'rotational': ('rotational',), 'added_mass': ('added_mass',)}


class CaseError(RuntimeError):
    """The case's simulation ended before its averaging window was complete."""


@lru_cache(maxsize=8)
def _robot(path: str) -> RobotDescription:
    return load_robot(path)


def _hinge_drive(robot: RobotDescription) -> dict:
    """{passive hinge joint: crank name} - the crank that drives a joint above the hinge's body."""
    bodies = {b['name']: b for b in robot.raw['multibody']['bodies']}
    joint_body = {b['joint']['name']: b['name'] for b in bodies.values() if b.get('joint')}
    crank_of = {cj.joint: c.name for c in robot.cranks for cj in c.joints}
    out = {}
    for h in robot.passive_hinges:
        b = bodies.get(joint_body.get(h.joint, ''), None)
        while b is not None:
            j = (b.get('joint') or {}).get('name')
            if j in crank_of:
                out[h.joint] = crank_of[j]
                break
            b = bodies.get(b['parent'])
        else:
            out[h.joint] = robot.cranks[0].name if robot.cranks else ''
    return out


def pitch_signs(sim, robot: RobotDescription, drive_of: dict, delta_rad: float = 1e-4) -> dict:
    """{hinge joint: +1 or -1}: the sign that makes a positive pitch deviation move the wing's centre
    of mass (behind the leading-edge hinge, i.e. towards the trailing edge) the way a positive stroke
    moves it, from the model's geometry at the current state (finite displacement of delta_rad)."""
    m = sim.model
    d = mujoco.MjData(m)
    crank_joint = {c.name: (c.joints[0].joint, c.joints[0].sign) for c in robot.cranks}
    out = {}
    for h in robot.passive_hinges:
        jid = m.joint(h.joint).id
        body = int(m.jnt_bodyid[jid])
        crank = drive_of.get(h.joint)
        # the crank joint above this wing (its sign maps +stroke phi to the joint angle)
        cj = None
        for cname, (jn, sg) in crank_joint.items():
            if cname == crank:
                for c in robot.cranks:
                    if c.name == cname:
                        for j in c.joints:
                            b = body
                            while b > 0:
                                if m.body_jntnum[b] and any(m.jnt_bodyid[k] == b and m.joint(k).name == j.joint
                                                             for k in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b])):
                                    cj = (j.joint, j.sign)
                                b = int(m.body_parentid[b])
        if cj is None:
            out[h.joint] = 1.0
            continue

        def com_after(joint, dq):
            d.qpos[:] = sim.data.qpos
            d.qpos[m.jnt_qposadr[m.joint(joint).id]] += dq
            mujoco.mj_kinematics(m, d)
            return d.xipos[body].copy()

        p0 = com_after(h.joint, 0.0)
        dp_pitch = com_after(h.joint, delta_rad) - p0
        dp_stroke = com_after(cj[0], cj[1] * delta_rad) - p0
        out[h.joint] = 1.0 if float(dp_pitch @ dp_stroke) >= 0.0 else -1.0
    return out


def robot_facts(name_or_path: str) -> RobotFacts:
    """The robot facts the studies need, from its description."""
    from ..robot import robot_file
    path = str(robot_file(name_or_path))
    r = _robot(path)
    g = float(np.linalg.norm(r.raw['physics']['gravity']))
    hinge_bodies = set()
    bodies = r.raw['multibody']['bodies']
    for b in bodies:
        if b.get('joint') and b['joint']['name'] in {h.joint for h in r.passive_hinges}:
            hinge_bodies.add(b['name'])
    wings = tuple(s.name for s in r.surfaces if s.produces or s.body in hinge_bodies)
    tails = tuple(s.name for s in r.surfaces if s.receives)
    bias_lim = [max(abs(s.range[0]), abs(s.range[1])) for s in r.servos
                if s.command in (JOINT_WING_BIAS_LEFT, JOINT_WING_BIAS_RIGHT)]
    return RobotFacts(
        name=r.name, config_path=path, mass_kg=r.total_mass_kg, weight_N=r.total_mass_kg * g,
        f_hover_hz=(r.f_hover_hz or None), band_hz=tuple(r.frequency_band_hz),
        spring_stiffness={h.joint: h.stiffness_n_m_rad for h in r.passive_hinges},
        wings=wings, tails=tails, drives=tuple(c.name for c in r.cranks),
        has_rudder=JOINT_RUDDER in r.command_names, has_induced_flow=bool(tails),
        bias_limit_rad=min(bias_lim) if bias_lim else math.pi / 4, has_bias=bool(bias_lim),
        rudder_range_rad=next((tuple(s.range) for s in r.servos if s.command == JOINT_RUDDER), None))


def case_scenario(spec: CaseSpec, robot: RobotDescription) -> dict:
    """The scenario mapping of one case (fixed body, no ground, no noise)."""
    cmds = {c.command: spec.freq_hz for c in robot.cranks}
    names = set(robot.command_names)
    for n, v in ((JOINT_WING_BIAS_LEFT, spec.bias_left_rad), (JOINT_WING_BIAS_RIGHT, spec.bias_right_rad)):
        if n in names:
            cmds[n] = float(v)
        elif v:
            raise ValueError(f'robot {robot.name} has no {n} servo; a study case set it to {v}')
    if spec.rudder_rad is not None:
        if JOINT_RUDDER not in names:
            raise ValueError(f'robot {robot.name} has no rudder')
        cmds[JOINT_RUDDER] = float(spec.rudder_rad)
    return {
        'name': f'study_{spec.study}_{spec.label}', 'robot': str(robot.source),
        'duration': spec.settle_s + spec.average_s + 2 * robot.timestep_s
        + (spec.wake_history_s if spec.wake_settle_cycles else 0.0),   # room to wait for the wake
        'fixed_body': True, 'sensor_noise': False, 'ground': {'enabled': False, 'end_on_contact': False},
        'wind': {'constant': [float(w) for w in spec.wind_world_mps]},
        'commands': cmds, 'strip_velocity': spec.strip_velocity,
        'publish': {},
    }


def _wait_for_wake(sim, spec: CaseSpec, robot: RobotDescription, n_done: int) -> float:
    """Settle on in whole cycles until the wake delay T_d plus spec.wake_settle_cycles cycles has
    passed (the tails then see a settled induced flow), at most spec.wake_history_s longer; returns
    the settling time run (s)."""
    settle_s = spec.settle_s
    if not spec.wake_settle_cycles or spec.freq_hz <= 0 or not any(s.receives for s in robot.surfaces):
        return settle_s
    period = 1.0 / spec.freq_hz
    while not sim.done:
        need = sim.wake_delay_s + spec.wake_settle_cycles * period
        if not math.isfinite(need) or need <= settle_s + 1e-9 or settle_s + period > spec.settle_s + spec.wake_history_s:
            break
        settle_s += math.ceil((need - settle_s) / period - 1e-9) * period
        n = int(round(settle_s / sim.dt_s))
        sim.run(n - n_done)
        n_done = n
    return settle_s


def simulate_case(spec: CaseSpec) -> CaseResult:
    """Run one case in the simulator's fixed-body mode and record its averaging window."""
    from ..simulator import Simulator

    from ..aero import load_aero_params

    t_wall = time.perf_counter()
    robot = _robot(spec.robot)
    aero = load_aero_params()
    if spec.wake_history_s > aero.history_capacity_s:
        aero = aero.with_(history_capacity_s=spec.wake_history_s)
    sim = Simulator(robot, case_scenario(spec, robot), aero_params=aero)
    sim.record_strips = bool(spec.components)   # per-strip force terms (slower) only when asked
    m, d = sim.model, sim.data
    dt = sim.dt_s
    n_settle = int(round(spec.settle_s / dt))
    n_avg = int(round(spec.average_s / dt))
    n_rec = int(round(spec.record_s / dt))
    sim.run(n_settle)
    settle_s = _wait_for_wake(sim, spec, robot, n_settle)
    if sim.done and not sim.success:
        raise CaseError(f'study case {spec.label}: simulation ended during settling: {sim.end_detail}')

    S = len(sim.surface_names)
    cranks = [c.name for c in robot.cranks]
    hinges = [(h.joint, int(m.jnt_qposadr[m.joint(h.joint).id])) for h in robot.passive_hinges]
    tails = [i for i, s in enumerate(robot.surfaces) if s.receives]
    root = sim.root.body
    t = np.empty(n_avg)
    stroke = np.empty((len(cranks), n_avg))
    pitch = np.empty((len(hinges), n_avg))
    force = np.empty((n_avg, 3))
    torque = np.empty((n_avg, 3))
    surf = np.empty((S, n_avg, 3))
    induced = np.empty((n_avg, 3))
    delay = np.empty(n_avg)
    comp = {k: np.empty((n_avg, 3)) for k in COMPONENTS} if spec.components else {}
    scomp = {k: np.empty((S, n_avg, 3)) for k in COMPONENTS} if spec.components else {}
    strip_start = sim.aero_system.geometry.start[:-1]
    at_stop = np.zeros((len(hinges), n_avg), dtype=bool)
    jids = [m.joint(h.joint).id for h in robot.passive_hinges]
    jnames, _, _ = sim.joint_positions()
    jq = np.empty((len(jnames), n_avg))
    R = np.zeros(9)
    for k in range(n_avg):
        reason = sim.step()
        if reason is not None and not sim.success:
            raise CaseError(f'study case {spec.label}: simulation ended: {sim.end_detail}')
        res = sim.aero
        t[k] = sim.time_s
        phis = sim.stroke_angles()
        for i, c in enumerate(cranks):
            stroke[i, k] = phis[c]
        for i, (j, qa) in enumerate(hinges):
            pitch[i, k] = d.qpos[qa] - m.qpos_spring[qa]
            lo, hi = m.jnt_range[jids[i]]
            at_stop[i, k] = not (lo < d.qpos[qa] < hi)
        mujoco.mju_quat2Mat(R, d.qpos[sim.root.qadr + 3:sim.root.qadr + 7])
        Rb = R.reshape(3, 3)
        com = d.subtree_com[root]
        f_s = res.force_total[0]                       # (S, 3) world
        m_s = res.moment_about(com)[0]                 # (S, 3) world, about the robot com
        force[k] = Rb.T @ f_s.sum(axis=0)
        torque[k] = Rb.T @ m_s.sum(axis=0)
        surf[:, k, :] = f_s @ Rb
        induced[k] = sim.induced_velocity
        dl = sim.wake_delay_s
        delay[k] = dl if (tails and math.isfinite(dl)) else math.nan
        jq[:, k] = d.qpos[sim.root.joint_qadr]
        if comp and res.lift is not None:
            for name, terms in COMPONENTS.items():
                per_surface = sum(np.add.reduceat(getattr(res, a)[0], strip_start, axis=0) for a in terms)
                scomp[name][:, k, :] = per_surface @ Rb
                comp[name][k] = per_surface.sum(axis=0) @ Rb
        elif comp:   # the simulator gave no per-strip terms this step: no split for this case
            comp, scomp = {}, {}
    t_rel = t - t[0] + dt
    rec_sl = slice(n_avg - n_rec, n_avg)
    record = {'t_s': t[rec_sl].copy(), 'joints': {n: jq[i, rec_sl].copy() for i, n in enumerate(jnames)},
              'force_N': force[rec_sl].copy(), 'torque_Nm': torque[rec_sl].copy(),
              'induced_mps': induced[rec_sl].copy()} if n_rec > 0 else {}
    drive_of = _hinge_drive(robot)
    signs = pitch_signs(sim, robot, drive_of)
    return CaseResult(
        spec=spec, dt_s=dt, t_s=t_rel,
        stroke_rad={c: stroke[i] for i, c in enumerate(cranks)},
        pitch_dev_rad={j: pitch[i] for i, (j, _) in enumerate(hinges)},
        force_N=force, torque_Nm=torque,
        surface_force_N={n: surf[i] for i, n in enumerate(sim.surface_names)},
        induced_mps=induced, delay_s=delay, record=record,
        wall_s=time.perf_counter() - t_wall,
        pitch_drive=drive_of, components_N=comp, pitch_sign=signs, tails=tuple(robot.surfaces[i].name for i in tails),
        at_stop={j: at_stop[i] for i, (j, _) in enumerate(hinges)},
        stop_rad={h.joint: h.stop_rad for h in robot.passive_hinges},
        surface_components_N={n: {c: v[i] for c, v in scomp.items()} for i, n in enumerate(sim.surface_names)}
        if scomp else {},
        settle_s=settle_s, surface_hinge=_surface_hinge(robot),
    )


def _surface_hinge(robot: RobotDescription) -> dict:
    """{surface: passive hinge joint of its body} for the surfaces on a pitching wing."""
    hinges = {h.joint for h in robot.passive_hinges}
    joint_of = {b['name']: (b.get('joint') or {}).get('name') for b in robot.raw['multibody']['bodies']}
    return {s.name: joint_of.get(s.body) for s in robot.surfaces if joint_of.get(s.body) in hinges}
