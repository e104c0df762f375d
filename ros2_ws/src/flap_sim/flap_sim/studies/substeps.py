"""substeps: what limits the simulator's MuJoCo step, and how the results converge with substeps.

Two parts (numbers from config/studies.yaml `substeps`):

1. Linearised hinge loads. From the held robot's state through one cycle at each frequency (the
   robot's own substeps), each blade-element term's hinge moment is differentiated numerically with
   respect to the passive pitch joint's rate (D = -d tau / d q_dot, N m s/rad) and its acceleration
   (A = -d tau / d q_ddot, kg m^2: an added pitch inertia), the acceleration entering as the kernel
   gets it (mj_rnePostConstraint's cacc). Against the hinge's own inertia I (the mass matrix' diagonal)
   they give the classic stability numbers of an explicit coupling at a step h: D h / I < 2 for an
   explicit damping, A / I < 1 for an added mass fed one step late (partitioned fluid-structure
   instability).
2. Convergence. The held body at f_hover: mean thrust (body z) and the passive pitch's amplitude
   (half its peak-to-peak) and maximum, over whole cycles after the settling; the free body (open
   loop from rest): mean thrust over cycles free_cycles; each at every count in `counts`, also
   without the stoppers (joint limits off) and without stoppers and aerodynamics, and at one substep
   with the aerodynamics off, without the rotational force, and with softer stoppers.
"""
from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from ..aero.params import load_aero_params
from ..kinematics import surface_kinematics
from ..robot import load_robot
from ..simulator import Simulator

# blade-element terms: (per-strip force, its point of action) pairs of AeroResult
TERMS = {'translational': (('lift', 'cop_translational'), ('drag', 'cop_translational')),
         'rotational': (('rotational', 'cop_rotational'),), 'added_mass': (('added_mass', 'cop_added_mass'),)}
COLUMNS = ['part', 'case', 'freq_hz', 'substeps', 'value', 'unit', 'what']


def _scenario(freq_hz: float, fixed: bool, duration_s: float) -> dict:
    return {'name': 'substeps', 'robot': 'default', 'duration': duration_s, 'seed': 1, 'fixed_body': fixed,
            'ground': {'enabled': False}, 'sensor_noise': False,
            'start': {'position': [0.0, 0.0, 1.5], 'rpy': [0.0, 0.0, 0.0]},
            'commands': {'wing_bias_left': 0.0, 'wing_bias_right': 0.0, 'rudder': 0.0}}


def _simulator(robot_path, freq_hz, substeps, fixed, duration_s, aero=None, stop_timeconst_s=None, stoppers=True):
    robot = load_robot(robot_path)
    robot.raw['physics']['substeps'] = int(substeps)
    sc = _scenario(freq_hz, fixed, duration_s)
    sc['commands'].update({c.command: freq_hz for c in robot.cranks})
    sim = Simulator(robot=robot, scenario=sc, aero_params=aero)
    for h in robot.passive_hinges:
        j = sim.model.joint(h.joint).id
        if stop_timeconst_s is not None:
            sim.model.jnt_solref[j, 0] = stop_timeconst_s
        if not stoppers:
            sim.model.jnt_limited[j] = 0
    return sim


def _hinge_torques(sim, jid: int, surface: int) -> dict:
    """Each term's moment about the joint axis (N m) from the current MuJoCo state."""
    d, sf = sim.data, sim.surfaces
    surface_kinematics(*sf.mj_views, *sf.kin_out, False)
    res = sim.aero_system.evaluate(sim.kinematics, per_strip=True)
    sl = sim.aero_system.slices[surface]
    anchor, axis = d.xanchor[jid].copy(), d.xaxis[jid].copy()
    out = {}
    for term, parts in TERMS.items():
        out[term] = float(sum(np.sum(np.cross(np.asarray(getattr(res, p))[0, sl] - anchor,
                                              np.asarray(getattr(res, f))[0, sl]) @ axis) for f, p in parts))
    return out


def linearised_hinge(sim, joint: str, surface: str, eps_rate: float, eps_acc: float) -> dict:
    """{'D': {term: N m s/rad}, 'A': {term: kg m^2}, 'I': kg m^2} at the simulator's present state
    (the state is put back afterwards)."""
    m, d, sf = sim.model, sim.data, sim.surfaces
    jid = m.joint(joint).id
    dof = m.jnt_dofadr[jid]
    s_idx = sim.surface_names.index(surface)
    qvel, qacc = d.qvel.copy(), d.qacc.copy()

    def state(arr=None, delta=0.0):
        d.qvel[:] = qvel
        d.qacc[:] = qacc
        if arr is not None:
            getattr(d, arr)[dof] += delta
        mujoco.mj_fwdPosition(m, d)
        mujoco.mj_fwdVelocity(m, d)
        mujoco.mj_rnePostConstraint(m, d)
        surface_kinematics(*sf.mj_views, *sf.acc_out, True)

    out = {}
    for key, arr, eps in (('D', 'qvel', eps_rate), ('A', 'qacc', eps_acc)):
        state(arr, eps)
        hi = _hinge_torques(sim, jid, s_idx)
        state(arr, -eps)
        lo = _hinge_torques(sim, jid, s_idx)
        out[key] = {t: -(hi[t] - lo[t]) / (2.0 * eps) for t in TERMS}
    state()
    e = np.zeros(m.nv)
    e[dof] = 1.0
    Me = np.zeros(m.nv)
    mujoco.mj_mulM(m, d, Me, e)
    out['I'] = float(Me[dof])
    return out


def _pitch_dev(sim, hinges):
    m, d = sim.model, sim.data
    return [float(d.qpos[m.jnt_qposadr[m.joint(h.joint).id]] - m.qpos_spring[m.jnt_qposadr[m.joint(h.joint).id]])
            for h in hinges]


def held_run(robot_path, freq_hz, substeps, settle_s, cycles, aero=None, stop_timeconst_s=None,
             stoppers=True) -> dict:
    """Held body: mean thrust (N, body z), pitch amplitude (rad, half peak-to-peak of the first
    hinge's deviation from its bias) and the largest |deviation| of any hinge, over `cycles` whole
    cycles after settle_s; end reason."""
    period = 1.0 / freq_hz
    n_settle = int(math.ceil(settle_s / period))
    sim = _simulator(robot_path, freq_hz, substeps, True, (n_settle + cycles) * period + 0.01, aero, stop_timeconst_s,
                     stoppers)
    hinges = sim.robot.passive_hinges
    t0 = n_settle * period
    n_avg = int(round(cycles * period / sim.dt_s))
    sim.run(int(round(t0 / sim.dt_s)))
    fz, dev = [], []
    for _ in range(n_avg):
        if sim.step() is not None:
            break
        fz.append(float(np.sum(sim.aero.force_total[0, :, 2])))       # held upright: world z = body z
        dev.append(_pitch_dev(sim, hinges))
    dev = np.array(dev) if dev else np.zeros((1, len(hinges)))
    return {'thrust_N': float(np.mean(fz)) if len(fz) == n_avg else math.nan,
            'pitch_amplitude_rad': 0.5 * float(np.ptp(dev[:, 0])), 'pitch_max_rad': float(np.max(np.abs(dev))),
            'end': sim.end_reason.value if sim.end_reason else 'duration'}


def free_run(robot_path, freq_hz, substeps, first_cycle, last_cycle, stoppers=True) -> float:
    """Free body, open loop from rest at freq_hz: mean aerodynamic thrust (N, body z) over cycles
    first_cycle .. last_cycle (whole cycles; nan if the run ended before)."""
    period = 1.0 / freq_hz
    sim = _simulator(robot_path, freq_hz, substeps, False, (last_cycle + 1) * period + 0.01, stoppers=stoppers)
    bid = sim.model.body(sim.robot.raw['multibody']['root']).id
    n0, n1 = int(round(first_cycle * period / sim.dt_s)), int(round((last_cycle + 1) * period / sim.dt_s))
    sim.run(n0)
    fz = []
    for _ in range(n1 - n0):
        if sim.step() is not None:
            return math.nan
        F = np.sum(sim.aero.force_total[0], axis=0)
        fz.append(float(sim.data.xmat[bid].reshape(3, 3)[:, 2] @ F))
    return float(np.mean(fz))


def run(params: dict, robot_path, f_hover_hz: float) -> list[dict]:
    """Both parts; one row per figure (COLUMNS)."""
    p = params['substeps']
    rows = []
    lin = p['linearisation']
    h = 1e-3 * lin['step_ms']
    for f in p['linearisation']['freqs_hz']:
        sim = _simulator(robot_path, f, load_robot(robot_path).raw['physics']['substeps'], True, 1e6)
        sim.run(int(round(lin['settle_s'] / sim.dt_s)))
        samples = []
        for _ in range(int(round(1.0 / f / sim.dt_s))):
            sim.step()
            samples.append(linearised_hinge(sim, lin['joint'], lin['surface'], lin['eps_rate'], lin['eps_acc']))
        inertia = samples[0]['I']
        for term in TERMS:
            Dh = np.array([s['D'][term] for s in samples]) * h / inertia
            A = np.array([s['A'][term] for s in samples]) / inertia
            rows.append({'part': 'linearised', 'case': term, 'freq_hz': f, 'substeps': sim.substeps,
                         'value': float(np.max(np.abs(Dh))), 'unit': '1',
                         'what': f'max |D h / I| over a cycle, h = {lin["step_ms"]:g} ms (explicit limit 2)'})
            rows.append({'part': 'linearised', 'case': term, 'freq_hz': f, 'substeps': sim.substeps,
                         'value': float(np.max(np.abs(A))), 'unit': '1',
                         'what': 'max |A / I| over a cycle (one-step-late added inertia; limit 1)'})
        rows.append({'part': 'linearised', 'case': 'hinge_inertia', 'freq_hz': f, 'substeps': sim.substeps,
                     'value': inertia, 'unit': 'kg m^2', 'what': 'I: mass matrix diagonal of the pitch joint'})
    conv = p['convergence']
    f = f_hover_hz
    aero = load_aero_params()
    no_aero = dataclasses.replace(aero, rho_kg_m3=conv['no_aero_rho'])
    variants = [('default', n, None, None, True) for n in conv['counts']]
    variants += [('no_stoppers', n, None, None, False) for n in conv['counts']]
    variants += [('no_aero_no_stop', n, no_aero, None, False) for n in conv['counts']]
    variants += [('no_aero', 1, no_aero, None, True),
                 ('no_rotational', 1, dataclasses.replace(aero, x0_hat=0.75), None, True),
                 ('soft_stopper', 1, None, conv['soft_stop_timeconst_s'], True)]
    for case, n, ap, tc, stops in variants:
        r = held_run(robot_path, f, n, conv['settle_s'], conv['cycles'], ap, tc, stops)
        for key, unit in (('thrust_N', 'N'), ('pitch_amplitude_rad', 'rad'), ('pitch_max_rad', 'rad')):
            rows.append({'part': 'held', 'case': case, 'freq_hz': f, 'substeps': n, 'value': r[key], 'unit': unit,
                         'what': key + ('' if r['end'] == 'duration' else f' (ended: {r["end"]})')})
    for case, stops in (('default', True), ('no_stoppers', False)):
        for n in conv['counts']:
            rows.append({'part': 'free', 'case': case, 'freq_hz': f, 'substeps': n,
                         'value': free_run(robot_path, f, n, conv['free_cycles'][0], conv['free_cycles'][1], stops),
                         'unit': 'N', 'what': f'thrust_N over cycles {conv["free_cycles"][0]}..{conv["free_cycles"][1]}'})
    return rows


def format_table(rows: list[dict]) -> str:
    lines = [f'{"part":10s} {"case":15s} {"f Hz":>6s} {"sub":>4s} {"value":>11s}  what']
    for r in rows:
        lines.append(f'{r["part"]:10s} {r["case"]:15s} {r["freq_hz"]:6.2f} {r["substeps"]:4d} {r["value"]:11.4g}  '
                     f'{r["unit"]}: {r["what"]}')
    return '\n'.join(lines)
