"""The Simulator's parts, built from the robot, the scenario and the settings: commands, MuJoCo
indices, drives, aerodynamic surfaces and their kinematics buffers, the wake, the initial state."""
from __future__ import annotations

import dataclasses

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from flap_msgs_py.config import ConfigError

from .drives import (Drives, apply_drives, new_bias_hinges, new_crank_joints, new_cranks, new_servos,
                     prescribed_accelerations)
from .kinematics import Wake, surface_kinematics
from .robot import RobotDescription
from .scenario import Scenario


def check_commands(robot: RobotDescription, sc: Scenario) -> None:
    """ConfigError (scenario file, key, name, fix with did-you-mean) when the scenario's `commands` or
    a `command_steps` entry names an actuator command the robot does not listen to."""
    from flap_msgs_py.errors import did_you_mean
    known = list(robot.command_names)
    keyed = [('scenario.commands', sc.raw['commands'])]
    keyed += [(f'scenario.command_steps[{i}].values', st['values']) for i, st in enumerate(sc.raw['command_steps'])]
    for key, values in keyed:
        for name in values:
            if name not in known:
                raise ConfigError(f"{sc.source or sc.name}: key '{key}.{name}': {name!r} is not an actuator command "
                                  f"of robot {robot.name!r} ({robot.source}){did_you_mean(name, known)}. "
                                  f"Fix: use one of {known}")


def initial_commands(robot: RobotDescription, sc: Scenario) -> dict:
    """{command name: value}: the scenario's `commands`, else hover frequency / the servos' initial
    values (names checked by check_commands)."""
    given = sc.raw['commands']
    cmds = {c.command: float(given.get(c.command, robot.f_hover_hz)) for c in robot.cranks}
    cmds.update({n: float(given.get(n, 0.0)) for n in robot.offset_commands})
    cmds.update({s.command: float(given.get(s.command, s.initial)) for s in robot.servos})
    return cmds


def command_schedule(sc: Scenario, dt_s: float) -> list:
    """[(step index, {name: value})] of the scenario's command_steps, in time order."""
    return sorted(((int(round(st['t'] / dt_s)), st['values']) for st in sc.raw['command_steps']), key=lambda x: x[0])


@dataclass(frozen=True)
class RootIndices:
    """The root body (id, qpos / dof address of its free joint), the other joints (names, qpos /
    dof addresses) and the IMU site (id, offset from the root's frame, m)."""
    body: int
    qadr: int
    vadr: int
    joint_names: list
    joint_qadr: np.ndarray
    joint_vadr: np.ndarray
    imu_site: int
    imu_offset: np.ndarray


def root_indices(m: mujoco.MjModel, robot: RobotDescription) -> RootIndices:
    root = m.body(robot.root)
    jid = m.body_jntadr[root.id]
    names = [m.joint(j).name for j in range(m.njnt) if j != jid]
    imu = m.site('imu').id
    if m.site_bodyid[imu] != root.id:
        raise ValueError(f'robot {robot.name}: imu_site must be on the root body {robot.root!r}')
    return RootIndices(root.id, int(m.jnt_qposadr[jid]), int(m.jnt_dofadr[jid]), names,
                       np.array([m.jnt_qposadr[m.joint(n).id] for n in names], dtype=np.int64),
                       np.array([m.jnt_dofadr[m.joint(n).id] for n in names], dtype=np.int64),
                       imu, np.array(m.site_pos[imu]))


def build_drives(robot: RobotDescription, m: mujoco.MjModel, commands: dict, flapping: bool) -> Drives:
    """The drives' state: cranks at phase 0 and their commanded frequency (0 unless `flapping`),
    servos at their commands; the MuJoCo actuators, joints and hinges they drive."""
    cr = robot.cranks
    cranks = new_cranks([c.amplitude_rad for c in cr], [c.mean_rad for c in cr], [c.frequency_range_hz for c in cr],
                        [c.frequency_slew_hz_s for c in cr], [commands[c.command] if flapping else 0.0 for c in cr],
                        [c.kv / c.kp if c.kp > 0 else 0.0 for c in cr])
    joint = lambda name: m.joint(name).id
    joints = new_crank_joints([(i, m.actuator(f'crank_{c.name}_{cj.joint}').id, m.jnt_qposadr[joint(cj.joint)],
                                m.jnt_dofadr[joint(cj.joint)], cj.sign, cj.offset_rad)
                               for i, c in enumerate(cr) for cj in c.joints])
    sv = robot.servos
    servos = new_servos([commands[s.command] for s in sv], [s.slew_rad_s for s in sv], [s.range[0] for s in sv],
                        [s.range[1] for s in sv],
                        [m.actuator(f'servo_{s.name}').id if s.kind != 'spring_bias' else -1 for s in sv],
                        [s.kind == 'position' for s in sv], [(s.kv / s.kp) if s.kp > 0 else 0.0 for s in sv])
    index = {s.name: i for i, s in enumerate(sv)}
    hinges = new_bias_hinges([(index[h.bias_servo], h.bias_sign, h.stop_rad, m.jnt_qposadr[joint(h.joint)],
                               joint(h.joint)) for s in sv for h in robot.passive_hinges if h.bias_servo == s.name])
    return Drives(cranks, servos, joints, hinges)


@dataclass(frozen=True)
class Surfaces:
    """The aerodynamic surfaces in MuJoCo: names, body and site ids, the bodies that get a wrench;
    the argument tuples of kinematics.surface_kinematics: mj_views (MuJoCo's arrays, fixed for
    the model's life), kin_out (into the aero input) and acc_out (the accelerations' pass: its
    positions and velocities go to scratch, acc and omega_dot into the aero input)."""
    names: list
    surf_body: np.ndarray
    surf_site: np.ndarray
    wrench_bodies: np.ndarray
    mj_views: tuple
    kin_out: tuple
    acc_out: tuple


def build_aero(robot: RobotDescription, sc: Scenario, params):
    """(aero params with the scenario's strip_velocity, strip geometries, AeroSystem)."""
    from .aero import AeroSystem, load_aero_params, load_strip_table
    params = params if params is not None else load_aero_params()
    if sc.raw['strip_velocity']:
        params = params.with_(strip_velocity=sc.raw['strip_velocity'])
    geoms = []
    for s in robot.surfaces:
        tbl = list(s.table)
        g = load_strip_table(tbl[0], tbl[1] if len(tbl) > 1 else None,
                             n_strips=(s.n_strips or None) if len(tbl) > 1 else None, name=s.name,
                             span_axis=tuple(s.span_axis), chord_axis=tuple(s.chord_axis))
        if s.scale != 1.0:          # a resized surface (design sweeps): every length about the origin
            g = dataclasses.replace(g, leading_edge_m=g.leading_edge_m * s.scale, chord_m=g.chord_m * s.scale,
                                    width_m=g.width_m * s.scale)
        geoms.append(g)
    return params, geoms, AeroSystem(geoms, params, reuse_buffers=True)   # results overwritten each call


def build_surfaces(robot: RobotDescription, m: mujoco.MjModel, d: mujoco.MjData, kin) -> Surfaces:
    """kin: the aero input (AeroSystem.new_kinematics(batch=1), views into its packed buffer)."""
    S = len(robot.surfaces)
    body = np.array([m.body(s.body).id for s in robot.surfaces], dtype=np.int64)
    site = np.array([m.site(f'surface_{s.name}').id for s in robot.surfaces], dtype=np.int64)
    z = np.zeros
    mj = (d.xmat, d.xipos, d.cvel, d.cacc, d.subtree_com, d.site_xpos, m.body_rootid, body, site,
          np.array(m.opt.gravity))
    kin_out = (kin.origin, kin.R, kin.v, kin.omega, kin.acc, kin.omega_dot, kin.com, kin.v_com, kin.point)
    acc_out = (z((1, S, 3)), z((1, S, 3, 3)), z((1, S, 3)), z((1, S, 3)), kin.acc, kin.omega_dot, z((1, S, 3)),
               z((1, S, 3)), z((1, S, 3)))
    return Surfaces([s.name for s in robot.surfaces], body, site, np.unique(body), mj, kin_out, acc_out)


def build_wake(robot: RobotDescription, params, dt_s: float) -> Wake:
    """One wake group per distance of the receiving surfaces (in surface order), empty histories."""
    S = len(robot.surfaces)
    distances: list = []
    group = np.full(S, -1, dtype=np.int64)
    for i, s in enumerate(robot.surfaces):
        if s.receives:
            if s.distance_m not in distances:
                distances.append(s.distance_m)
            group[i] = distances.index(s.distance_m)
    G = len(distances)
    n_cap = int(round(params.history_capacity_s / dt_s)) + 1
    producers = np.array([i for i, s in enumerate(robot.surfaces) if s.produces], dtype=np.int64)
    return Wake(producers, group, np.zeros(3), np.zeros((G, n_cap, 3)), np.zeros((G, n_cap)),
                np.tile(np.array([-1, 0], dtype=np.int64), (G, 1)), np.array(distances, dtype=float).reshape(G),
                np.full(G, math.inf), np.zeros((max(G, 1), 3)), float(params.rho_kg_m3), float(params.S_d_m2),
                float(params.history_capacity_s), bool(producers.shape[0] and G))


def set_initial_state(sim) -> None:
    """Root at the start pose, crank joints on their stroke, servos and hinges at their bias, the
    drives' controls; then mj_forward and the accelerations of the first step's aerodynamics."""
    m, d, dr, robot = sim.model, sim.data, sim.drives, sim.robot
    sim.hold_root(0.0)
    cj, cr = dr.joints, dr.cranks
    for k in range(cj.crank.shape[0]):
        c = cj.crank[k]
        d.qpos[cj.qadr[k]] = cj.sign[k] * cr.phi[c] + cj.offset[k]
        d.qvel[cj.vadr[k]] = cj.sign[k] * cr.phi_dot[c]
    apply_drives(dr, d.ctrl, m.qpos_spring, m.jnt_range)
    for i, s in enumerate(robot.servos):
        value = dr.servos.out.value[i]
        if dr.servos.actuator[i] >= 0:
            d.qpos[m.jnt_qposadr[m.joint(s.joint).id]] = value
        for h in robot.passive_hinges:
            if h.bias_servo == s.name:
                d.qpos[m.jnt_qposadr[m.joint(h.joint).id]] = h.bias_sign * value
    if sim.fixed_body:
        m.dof_armature[sim.root.vadr:sim.root.vadr + 6] += sim.settings['fixed_body_armature']
    refresh_accelerations(sim)


def refresh_accelerations(sim) -> None:
    """mj_forward on the state as it is, then the accelerations the next step's aerodynamics read
    (the drives' prescribed ones, mj_rnePostConstraint, the surfaces' acceleration pass)."""
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)
    prescribed_accelerations(sim.drives, d.qacc)
    mujoco.mj_rnePostConstraint(m, d)
    surface_kinematics(*sim.surfaces.mj_views, *sim.surfaces.acc_out, True)
