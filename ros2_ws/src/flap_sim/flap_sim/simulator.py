"""The simulator: MuJoCo multibody + blade-element aerodynamics, drives, wind, sensors.

One step (1 ms, the robot's physics.timestep):
 1. drives: crank PD targets (phase from the slew-limited frequency) and servo outputs; a passive
    hinge's spring equilibrium (m.qpos_spring) and stoppers (m.jnt_range) follow its bias servo;
 2. mj_step1 (positions, velocities);
 3. aerodynamics from that state: every surface frame's origin, rotation, velocity and angular
    velocity (accelerations from the previous step's mj_rnePostConstraint, one step = 1 ms old);
    the kernel computes each strip point's velocity; free flow = wind + (for receiving surfaces)
    the induced velocity produced one wake delay earlier;
 4. the per-surface totals go into xfrc_applied, once per body (force at the body com + moment
    about it; MuJoCo turns each row into generalised forces with mj_applyFT);
 5. mj_step2 (accelerations, integration); the wings' translational lift feeds the induced flow;
 6. sensors sample the new state; end conditions are checked.

Steps 1-5 of all substeps and the wake update run in one compiled call (kinematics.simulator_step,
which calls mj_step1 / mj_step2 / mj_rnePostConstraint through their C addresses); the Python step
(_step_python, used in fixed-body mode) does the same operations in the same order, and
tests/sim/test_simulator.py checks the two give the same state bit for bit.

Why the bias moves m.qpos_spring and m.jnt_range: the real servo sets the angle the wing's spring
and stoppers are anchored to on the link; a servo much faster than the wing's pitch dynamics is a
prescribed (slew-limited) anchor angle, so the hinge torque is -k (q - bias) and the stoppers sit at
bias +- stop, acting between link and wing like the physical parts. A position actuator with
kp = k would give the same torque but not move the stoppers, and an extra servo joint would add a
massless stiff degree of freedom.

Fixed-body mode holds the root on the scenario's start pose moving with its start velocity (linear,
world; angular, body): the root's state is written each step and a large armature on its degrees
of freedom makes the flapping parts see a base that does not yield within a step.

Time: `time_ns` is step * timestep (integer ns). Sensor samples and ground truth are stamped with
the time of the state they describe.
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import mujoco
import numpy as np

from flap_msgs_py.conversions import merge_joint_values, rot_from_euler_zyx

from .drives import CrankKinematics, SlewLimiter
from .kinematics import (apply_surface_wrenches, free_flow, induced_velocity, mujoco_functions, simulator_step,
                         state_check, surface_kinematics, wake_step)
from .robot import RobotDescription, build_model, load_robot
from .scenario import Scenario, load_scenario, load_sim_settings, scenario_from_dict
from .sensors import ImuSensor, MocapSensor
from .wind import WindModel

END_DURATION = 'duration'          # success
END_GROUND = 'ground_contact'
END_NAN = 'nan_state'
END_RUNAWAY = 'runaway'
END_ABORTED = 'aborted'
SUCCESS_REASONS = (END_DURATION,)


@dataclass
class TrueState:
    """Ground truth of the root body at t_ns: position_m (world), R (world-from-body), velocity_m_s
    (world), omega_body_rad_s (body), accel_m_s2 (world, last step), omega_dot_body (body)."""
    t_ns: int
    position_m: np.ndarray
    R: np.ndarray
    velocity_m_s: np.ndarray
    omega_body_rad_s: np.ndarray
    accel_m_s2: np.ndarray
    omega_dot_body: np.ndarray


_LOG = logging.getLogger('flap_sim.mujoco')
MUJOCO_WARNINGS: list = []          # the last MuJoCo warnings of this process (text), newest last


def _mujoco_warning(text: str) -> None:
    """MuJoCo's warnings go to the 'flap_sim.mujoco' logger (instead of MUJOCO_LOG.TXT in the cwd)."""
    MUJOCO_WARNINGS.append(text)
    del MUJOCO_WARNINGS[:-20]
    _LOG.warning('MuJoCo: %s', text)


def _default_scenario(robot_name: str) -> Scenario:
    return scenario_from_dict({'name': 'default', 'robot': robot_name, 'duration': 1e6}, '<default scenario>')


class Simulator:
    """MuJoCo robot + aerodynamics for one scenario.

    robot: RobotDescription, a robot name/path, or None (the scenario's robot); scenario: Scenario,
    name/path, dict (the `scenario:` mapping) or None (a long default run); seed: overrides the
    scenario's seed; aero_params: an AeroParams (default config/aero.yaml, with the scenario's
    strip_velocity override); settings: config/sim.yaml contents (default: read it).

    Use: `set_commands({name: value})`, `step()` (returns the end reason or None), `time_ns`,
    `true_state()`, `aero` (last AeroResult), `outputs()` (messages due now, see messages.py).
    """

    def __init__(self, robot=None, scenario=None, seed: int | None = None, aero_params=None, settings: dict | None = None):
        from .aero import AeroSystem, load_aero_params, load_strip_table
        if mujoco.get_mju_user_warning() is None:
            mujoco.set_mju_user_warning(_mujoco_warning)
        if scenario is None:
            sc = _default_scenario(robot.name if isinstance(robot, RobotDescription) else (robot or 'default'))
        else:
            sc = load_scenario(scenario)
        if seed is not None:
            sc = sc.with_(seed=seed)
        self.scenario = sc
        self.seed = sc.seed
        self.robot = robot if isinstance(robot, RobotDescription) else load_robot(robot or sc.raw['robot'])
        self.settings = settings if settings is not None else load_sim_settings(scenario=sc)
        raw = sc.raw
        self.fixed_body = bool(raw['fixed_body'])
        self.ground = bool(raw['ground']['enabled']) and not self.fixed_body
        self.end_on_ground = self.ground and raw['ground']['end_on_contact']
        self.model = m = build_model(self.robot, ground=self.ground)
        self.data = d = mujoco.MjData(m)
        self.substeps = int(self.robot.raw['physics']['substeps'])
        self.sub_dt_s = float(m.opt.timestep)
        self.dt_s = self.sub_dt_s * self.substeps
        self.dt_ns = int(round(self.dt_s * 1e9))
        self._ctrl, self._qpos_spring, self._jnt_range = d.ctrl, m.qpos_spring, m.jnt_range   # views, fixed
        self._qacc = d.qacc
        self._xfrc = d.xfrc_applied
        self.step_count = 0
        self.n_steps = int(round(sc.duration_s / self.dt_s))
        self.end_reason: str | None = None
        self.end_detail = ''

        # --- RNG streams: mocap, imu, wind (independent, fixed by the seed)
        ss = np.random.SeedSequence(self.seed)
        r_mocap, r_imu, r_wind = (np.random.Generator(np.random.PCG64(s)) for s in ss.spawn(3))

        # --- indices
        root = m.body(self.robot.root)
        self.root_body = root.id
        jid = m.body_jntadr[root.id]
        self.root_qadr = int(m.jnt_qposadr[jid])
        self.root_vadr = int(m.jnt_dofadr[jid])
        self.joint_names = [m.joint(j).name for j in range(m.njnt) if j != jid]
        self._joint_qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in self.joint_names], dtype=np.int64)
        self._joint_vadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in self.joint_names], dtype=np.int64)
        self.imu_site = m.site('imu').id
        self.imu_offset = np.array(m.site_pos[self.imu_site]) if m.site_bodyid[self.imu_site] == root.id else None
        if self.imu_offset is None:
            raise ValueError(f'robot {self.robot.name}: imu_site must be on the root body {self.robot.root!r}')
        self.gravity = np.array(m.opt.gravity)
        self._imu_offset_any = bool(np.any(self.imu_offset))

        # --- commands and drives
        self.command_names = self.robot.command_names
        cmds = {}
        for c in self.robot.cranks:
            cmds[c.command] = float(raw['commands'].get(c.command, self.robot.f_hover_hz))
        for s in self.robot.servos:
            cmds[s.command] = float(raw['commands'].get(s.command, s.initial))
        unknown = set(raw['commands']) - set(cmds)
        if unknown:
            raise ValueError(f'scenario {sc.name}: key scenario.commands: unknown names {sorted(unknown)}. '
                             f'Fix: use the robot\'s commands {list(self.command_names)}')
        self.commands = cmds
        self._steps = sorted(((int(round(st['t'] / self.dt_s)), st['values']) for st in raw['command_steps']),
                             key=lambda x: x[0])
        self._next_cmd_step = 0
        self.cranks = []
        for c in self.robot.cranks:
            f0 = cmds[c.command] if raw['start']['flapping'] else 0.0
            kin = CrankKinematics(c.amplitude_rad, c.mean_rad, c.frequency_range_hz, c.frequency_slew_hz_s, f0)
            acts = np.array([m.actuator(f'crank_{c.name}_{cj.joint}').id for cj in c.joints], dtype=np.int64)
            qadr = np.array([m.jnt_qposadr[m.joint(cj.joint).id] for cj in c.joints], dtype=np.int64)
            vadr = np.array([m.jnt_dofadr[m.joint(cj.joint).id] for cj in c.joints], dtype=np.int64)
            sign = np.array([cj.sign for cj in c.joints])
            off = np.array([cj.offset_rad for cj in c.joints])
            self.cranks.append((c, kin, acts, qadr, vadr, sign, off, c.kv / c.kp if c.kp > 0 else 0.0,
                                list(zip(acts.tolist(), vadr.tolist(), sign.tolist(), off.tolist()))))
        self.servos = []
        for s in self.robot.servos:
            lim = SlewLimiter(cmds[s.command], s.slew_rad_s, s.range[0], s.range[1])
            act = m.actuator(f'servo_{s.name}').id if s.kind != 'spring_bias' else -1
            hinges = [(h, m.joint(h.joint).id, int(m.jnt_qposadr[m.joint(h.joint).id]))
                      for h in self.robot.passive_hinges if h.bias_servo == s.name]
            self.servos.append((s, lim, act, hinges, (s.kv / s.kp) if s.kp > 0 else 0.0, [math.nan]))
        # flat views of the drives for the per-substep loops
        self._crank_fast = [(kin, ff, pj) for (c, kin, acts, qadr, vadr, sign, off, ff, pj) in self.cranks]
        self._crank_cmd = [(kin, c.command) for (c, kin, *_r) in self.cranks]
        self._servo_cmd = [(lim, s.command) for (s, lim, *_r) in self.servos]
        self._servo_ctrl = [(lim, act, s.kind == 'position', ff) for (s, lim, act, hinges, ff, last) in self.servos
                            if act >= 0]
        self._servo_hinges = [(lim, hinges, last) for (s, lim, act, hinges, ff, last) in self.servos if hinges]
        self.fixed_hinges = [(h, m.joint(h.joint).id, int(m.jnt_qposadr[m.joint(h.joint).id]))
                             for h in self.robot.passive_hinges if not h.bias_servo]

        # --- aerodynamics
        params = aero_params if aero_params is not None else load_aero_params()
        if raw['strip_velocity']:
            params = params.with_(strip_velocity=raw['strip_velocity'])
        self.aero_params = params
        geoms = []
        for s in self.robot.surfaces:
            tbl = list(s.table)
            geoms.append(load_strip_table(tbl[0], tbl[1] if len(tbl) > 1 else None,
                                          n_strips=(s.n_strips or None) if len(tbl) > 1 else None, name=s.name,
                                          span_axis=tuple(s.span_axis), chord_axis=tuple(s.chord_axis)))
        self.strip_geometry = geoms
        self.aero_system = AeroSystem(geoms, params, reuse_buffers=True)   # results overwritten each call
        S = len(geoms)
        self.surface_names = [s.name for s in self.robot.surfaces]
        self._surf_body = np.array([m.body(s.body).id for s in self.robot.surfaces], dtype=np.int64)
        self._surf_site = np.array([m.site(f'surface_{s.name}').id for s in self.robot.surfaces], dtype=np.int64)
        self._wrench_bodies = np.unique(self._surf_body)
        z = np.zeros
        from .aero import SurfaceKinematics
        if hasattr(self.aero_system, 'new_kinematics'):
            # arrays are views into the aero system's packed input buffer: filled in place, no copy
            self._kin = self.aero_system.new_kinematics(batch=1)
            self._packed = True
        else:
            self._packed = False
            self._kin = SurfaceKinematics(z((1, S, 3)), z((1, S, 3, 3)), z((1, S, 3)), z((1, S, 3)),
                                          z((1, S, 3)), z((1, S, 3)), z((1, S, 3)), z((1, S, 3)))
        kin = self._kin
        self._k = dict(origin=kin.origin, R=kin.R, v=kin.v, omega=kin.omega, acc=kin.acc,
                       omega_dot=kin.omega_dot, com=kin.com, v_com=kin.v_com)
        self._point = getattr(kin, 'point', None)
        if self._point is None:
            self._point = z((1, S, 3))
        self._free_flow = getattr(kin, 'free_flow', None)
        if self._free_flow is None:
            self._free_flow = z((1, S, 3))
        self._acc_k = dict(origin=z((1, S, 3)), R=z((1, S, 3, 3)), v=z((1, S, 3)), omega=z((1, S, 3)),
                           com=z((1, S, 3)), v_com=z((1, S, 3)), point=z((1, S, 3)))   # scratch
        self._producers = [i for i, s in enumerate(self.robot.surfaces) if s.produces]
        self._rho, self._S_d = params.rho_kg_m3, params.S_d_m2
        self._wake_capacity_s = params.history_capacity_s
        self._wakes = {}
        for i, s in enumerate(self.robot.surfaces):
            if s.receives:
                wake = self._wakes.get(s.distance_m)
                if wake is None:
                    # [ring of u_i (n_cap, 3), ring of |u_i|, [head, count], receivers, delayed u, delay,
                    #  distance]: the compiled WakeDelay (kinematics.wake_step), same capacity rule
                    n_cap = int(round(params.history_capacity_s / self.dt_s)) + 1
                    wake = self._wakes[s.distance_m] = [np.zeros((n_cap, 3)), np.zeros(n_cap),
                                                       np.array([-1, 0], dtype=np.int64), [], np.zeros(3), math.inf,
                                                       s.distance_m]
                wake[3].append(i)
        # receivers' wake group (-1: none) and the groups' delayed velocities, for kinematics.free_flow
        self._wake_u = np.zeros((max(len(self._wakes), 1), 3))
        self._wake_of_surface = np.full(S, -1, dtype=np.int64)
        n_cap = int(round(params.history_capacity_s / self.dt_s)) + 1
        G = len(self._wakes)
        self._wake_hist = (np.zeros((G, n_cap, 3)), np.zeros((G, n_cap)), np.tile(np.array([-1, 0], dtype=np.int64), (G, 1)),
                           np.array([w[6] for w in self._wakes.values()], dtype=float).reshape(G), np.full(G, math.inf))
        for g, w in enumerate(self._wakes.values()):
            w[4] = self._wake_u[g]
            w[0], w[1], w[2] = self._wake_hist[0][g], self._wake_hist[1][g], self._wake_hist[2][g]   # stacked
            self._wake_of_surface[w[3]] = g
        # argument tuples of the compiled kinematics (MuJoCo's array views are fixed for the model's life)
        k, ka = self._k, self._acc_k
        mj = (d.xmat, d.xipos, d.cvel, d.cacc, d.subtree_com, d.site_xpos, m.body_rootid, self._surf_body,
              self._surf_site, self.gravity)
        self._kin_args = mj + (k['origin'], k['R'], k['v'], k['omega'], k['acc'], k['omega_dot'], k['com'],
                               k['v_com'], self._point, False)
        self._kin_args_acc = mj + (ka['origin'], ka['R'], ka['v'], ka['omega'], k['acc'], k['omega_dot'], ka['com'],
                                   ka['v_com'], ka['point'], True)
        self.induced_velocity = np.zeros(3)         # u_i produced at the last step (world, m/s)
        self.aero = None                            # last AeroResult
        self._want_strips = False
        self.record_strips = False                  # True: per-strip outputs every step (studies)
        self.timing = None                          # enable_timing(): per-part wall time

        # --- wind, sensors
        self.wind_model = WindModel(raw['wind'], r_wind, self.dt_s)
        self.wind = self.wind_model.wind(0.0).copy()
        noise = bool(raw['sensor_noise'])
        self.mocap = MocapSensor(self.settings['sensors']['mocap'], self.dt_s, r_mocap, noise)
        self.imu = ImuSensor(self.settings['sensors']['imu'], self.dt_s, r_imu, noise)
        end = self.settings['end']
        self._max_speed, self._max_rate, self._max_dist = end['max_speed'], end['max_rate'], end['max_distance']

        # --- initial state
        st = raw['start']
        self._p0 = np.asarray(st['position'], dtype=float)
        self._R0 = rot_from_euler_zyx(*st['rpy'])
        self._v0 = np.asarray(st['velocity'], dtype=float)
        self._w0_body = np.asarray(st['angular_velocity'], dtype=float)
        self._set_root(0.0)
        for (c, kin, acts, qadr, vadr, sign, off, ff, _pj) in self.cranks:
            d.qpos[qadr] = sign * kin.phi_rad + off
            d.qvel[vadr] = sign * kin.phi_dot_rad_s
        self._apply_drives()
        for (s, lim, act, hinges, ff, _last) in self.servos:
            if act >= 0:
                d.qpos[m.jnt_qposadr[m.joint(s.joint).id]] = lim.value
            for (h, j, qa) in hinges:
                d.qpos[qa] = h.bias_sign * lim.value
        if self.fixed_body:
            m.dof_armature[self.root_vadr:self.root_vadr + 6] += self.settings['fixed_body_armature']
        mujoco.mj_forward(m, d)
        self._accelerations()
        self._time0 = float(d.time)
        self._R = np.zeros(9)
        self._acc_world = np.zeros(3)
        self._root_views = None
        self._imu_period, self._mocap_period = self.imu.period_steps, self.mocap.period_steps
        self._sample_sensors()
        self._wind_buf = np.zeros(3)
        self._step_fn = None
        self._compiled = None
        if not self.fixed_body:
            try:
                self._compiled = self._compiled_step_args()
            except (AttributeError, OSError, RuntimeError, ValueError) as exc:   # no MjData._address, no libmujoco
                _LOG.warning('flap_sim: compiled step unavailable (%s): using the Python step', exc)

    def _compiled_step_args(self):
        """Arrays of kinematics.simulator_step (the whole step compiled, MuJoCo called from it): the
        drives' state is held in arrays there, copied back into the drive objects after each step
        (so their attributes read as before). Fixed-body mode keeps the Python step (_set_root).
        MuJoCo's C functions are called directly: a MuJoCo fatal error (mju_error, e.g. its stack
        overflowing) then ends the process instead of raising mujoco.FatalError; warnings (bad
        state, contacts) go to the same handler as before."""
        m, d, S = self.model, self.data, len(self.surface_names)
        k_tot, self._res_tot = self.aero_system.kernel_call(self._kin, per_strip=False)
        k_strip, self._res_strip = self.aero_system.kernel_call(self._kin, per_strip=True)
        k, ka = self._k, self._acc_k
        mj = (d.xmat, d.xipos, d.cvel, d.cacc, d.subtree_com, d.site_xpos, m.body_rootid, self._surf_body,
              self._surf_site, self.gravity)
        kin_out = (k['origin'], k['R'], k['v'], k['omega'], k['acc'], k['omega_dot'], k['com'], k['v_com'], self._point)
        acc_out = (ka['origin'], ka['R'], ka['v'], ka['omega'], k['acc'], k['omega_dot'], ka['com'], ka['v_com'],
                   ka['point'])
        i64 = np.int64
        nc = len(self.cranks)
        ck, cf = np.zeros((nc, 6)), np.zeros((nc, 5))
        c_ff = np.array([ff for (_c, _k, _a, _q, _v, _s, _o, ff, _p) in self.cranks], dtype=float).reshape(nc)
        cj = [(ci, a, v, sg, of) for ci, (*_r, pj) in enumerate(self.cranks) for (a, v, sg, of) in pj]
        cj_crank = np.array([x[0] for x in cj], dtype=i64)
        cj_act = np.array([x[1] for x in cj], dtype=i64)
        cj_vadr = np.array([x[2] for x in cj], dtype=i64)
        cj_sign = np.array([x[3] for x in cj], dtype=float)
        cj_off = np.array([x[4] for x in cj], dtype=float)
        ns = len(self.servos)
        sv, sv_last = np.zeros((ns, 5)), np.full(ns, math.nan)
        sv_act = np.array([act for (_s, _l, act, *_r) in self.servos], dtype=i64).reshape(ns)
        sv_pos = np.array([s.kind == 'position' for (s, *_r) in self.servos], dtype=np.bool_).reshape(ns)
        sv_ff = np.array([ff for (_s, _l, _a, _h, ff, _last) in self.servos], dtype=float).reshape(ns)
        hs = [(i, h.bias_sign, h.stop_rad, qa, j) for i, (_s, _l, _a, hinges, _f, _last) in enumerate(self.servos)
              for (h, j, qa) in hinges]
        h_servo = np.array([x[0] for x in hs], dtype=i64)
        h_sign = np.array([x[1] for x in hs], dtype=float)
        h_stop = np.array([x[2] for x in hs], dtype=float)
        h_qadr = np.array([x[3] for x in hs], dtype=i64)
        h_jnt = np.array([x[4] for x in hs], dtype=i64)
        c_cmd, s_cmd = np.zeros(nc), np.zeros(ns)
        drives = (ck, cf, c_cmd, c_ff, cj_crank, cj_act, cj_vadr, cj_sign, cj_off,
                  sv, s_cmd, sv_act, sv_pos, sv_ff, sv_last, h_servo, h_sign, h_stop, h_qadr, h_jnt)
        for ci, (_c, kin, *_r) in enumerate(self.cranks):
            fr = kin.freq
            ck[ci] = (kin.amplitude, kin.mean, kin.theta_rad, kin.phi_rad, kin.phi_dot_rad_s, kin.phi_ddot_rad_s2)
            cf[ci] = (fr.value, fr.max_rate, fr.low, fr.high, fr.rate)
        for i, (_s, lim, _a, _h, _f, last) in enumerate(self.servos):
            sv[i] = (lim.value, lim.max_rate, lim.low, lim.high, lim.rate)
            sv_last[i] = last[0]
        U, SP, ST, dist, delays = self._wake_hist
        wake = (np.array(self._producers, dtype=i64), float(self._rho), float(self._S_d), self.induced_velocity,
                U, SP, ST, dist, float(self._wake_capacity_s), delays, bool(self._producers and self._wakes))
        self._c_cmd_names = [(i, c.command) for i, (c, *_r) in enumerate(self.cranks)]
        self._s_cmd_names = [(i, s.command) for i, (s, *_r) in enumerate(self.servos)]
        self._drive_arrays = drives
        self._crank_objs = [(kin, kin.freq) for (_c, kin, *_r) in self.cranks]
        self._servo_objs = [(lim, last) for (_s, lim, _a, _h, _f, last) in self.servos]
        self._wake_lists = list(self._wakes.values())
        fns = mujoco_functions()
        return (fns, m._address, d._address, self.substeps), (self.sub_dt_s, mj, kin_out, acc_out, d.ctrl, d.qacc,
                d.xfrc_applied, m.qpos_spring, m.jnt_range), (self._wake_of_surface, self._wake_u, self._free_flow,
                self._wrench_bodies, k_tot, k_strip, drives, wake, self.dt_s)

    # ------------------------------------------------------------ commands
    @property
    def time_ns(self) -> int:
        """Simulation time of the current state, integer ns."""
        return self.step_count * self.dt_ns

    @property
    def time_s(self) -> float:
        return self.step_count * self.dt_s

    @property
    def done(self) -> bool:
        return self.end_reason is not None

    @property
    def success(self) -> bool:
        return self.end_reason in SUCCESS_REASONS

    def set_commands(self, values: dict) -> dict:
        """Merge actuator commands by name (rad, Hz). Unknown names and non-finite values are rejected
        (the last good value is kept); returns {name: reason} of the rejected ones."""
        self.commands, rejected = merge_joint_values(self.commands, values, self.command_names)
        return rejected

    @property
    def crank_frequency_hz(self) -> float:
        """Current flapping frequency of the first crank (Hz), 0 without cranks."""
        return self.cranks[0][1].freq_hz if self.cranks else 0.0

    def servo_value(self, name: str) -> float:
        """Current (slew-limited) output of a servo by its name."""
        for (s, lim, *_rest) in self.servos:
            if s.name == name:
                return lim.value
        raise KeyError(f'no servo {name!r}; servos: {[s.name for s, *_ in self.servos]}')

    def stroke_angles(self) -> dict:
        """{crank name: phi (rad)}: the crank strokes now."""
        return {c.name: kin.phi_rad for (c, kin, *_rest) in self.cranks}

    # ------------------------------------------------------------ internals
    def _set_root(self, t_s: float) -> None:
        d, qa, va = self.data, self.root_qadr, self.root_vadr
        p = self._p0 + self._v0 * t_s
        R = self._R0
        w = self._w0_body
        th = float(np.linalg.norm(w)) * t_s
        if th > 0.0:
            k = w / np.linalg.norm(w)
            K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
            R = R @ (np.eye(3) + math.sin(th) * K + (1.0 - math.cos(th)) * (K @ K))
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).reshape(9))
        d.qpos[qa:qa + 3] = p
        d.qpos[qa + 3:qa + 7] = q
        d.qvel[va:va + 3] = self._v0
        d.qvel[va + 3:va + 6] = w

    def _apply_drives(self) -> None:
        ctrl = self._ctrl
        for kin, ff, per_joint in self._crank_fast:
            target = kin.phi_rad + ff * kin.phi_dot_rad_s
            for (a, _v, sg, of) in per_joint:
                ctrl[a] = sg * target + of
        for lim, act, position, ff in self._servo_ctrl:
            ctrl[act] = lim.value + ff * lim.rate if position else lim.value
        spring, rng = self._qpos_spring, self._jnt_range
        for lim, hinges, last in self._servo_hinges:
            v = lim.value
            if v != last[0]:                     # move springs and stoppers only when the bias moved
                last[0] = v
                for (h, j, qa) in hinges:
                    b = h.bias_sign * v
                    spring[qa] = b
                    rng[j, 0] = b - h.stop_rad
                    rng[j, 1] = b + h.stop_rad

    def _advance_drives(self) -> None:
        cmds, dt = self.commands, self.sub_dt_s
        for kin, name in self._crank_cmd:
            kin.step(cmds[name], dt)
        for lim, name in self._servo_cmd:
            target = cmds[name]
            if lim.rate != 0.0 or lim.value != min(max(target, lim.low), lim.high):
                lim.step(target, dt)             # a servo at rest on its target stays there

    def _accelerations(self) -> None:
        """cacc for the next step's aerodynamics: the crank joints' accelerations are the prescribed
        stroke's (exact, at the new time); the other joints' are the step just taken (1 ms old)."""
        qacc = self._qacc
        for (c, kin, acts, qadr, vadr, sign, off, ff, per_joint) in self.cranks:
            acc = kin.phi_ddot_rad_s2
            for (_a, v, sg, _of) in per_joint:
                qacc[v] = sg * acc
        mujoco.mj_rnePostConstraint(self.model, self.data)
        surface_kinematics(*self._kin_args_acc)

    def _aerodynamics(self) -> None:
        surface_kinematics(*self._kin_args)
        free_flow(self.wind, self._wake_of_surface, self._wake_u, self._free_flow)
        if self._packed:
            res = self.aero_system.evaluate(self._kin, per_strip=self._want_strips or self.record_strips)
        else:
            res = self.aero_system.evaluate(self._kin, self._free_flow, None, self._point,
                                            per_strip=self._want_strips or self.record_strips)
        self.aero = res
        apply_surface_wrenches(res.force_total, res.moment_point, self._surf_body, self._wrench_bodies, self._xfrc)

    def _update_wake(self) -> None:
        """Once per simulator step: the wings' translational lift -> induced velocity -> wake history."""
        res = self.aero
        if self._producers and self._wakes and res is not None:
            lift = res.lift_total[0, self._producers].sum(axis=0)
            induced_velocity(lift, self._rho, self._S_d, self.induced_velocity)
            f = self.crank_frequency_hz
            for w in self._wakes.values():
                w[5] = wake_step(w[0], w[1], w[2], self.induced_velocity, f, self.dt_s, w[6], self._wake_capacity_s, w[4])

    @property
    def wake_delay_s(self) -> float:
        """Current wake delay (s) of the first receiving group (inf: no induced flow at the tails yet)."""
        for w in self._wakes.values():
            return float(w[5])
        return math.inf

    @property
    def tail_induced_velocity(self) -> np.ndarray:
        """Delayed induced velocity the receiving surfaces see now (world, m/s)."""
        for w in self._wakes.values():
            return w[4]
        return np.zeros(3)

    def _sample_sensors(self) -> None:
        k = self.step_count
        imu_due = k % self._imu_period == 0           # = self.imu.due_sample(k)
        mocap_due = k % self._mocap_period == 0
        if not (imu_due or mocap_due):
            return
        v = self._root_views
        if v is None:                                 # views into MjData (fixed for the model's life)
            d, qa, va = self.data, self.root_qadr, self.root_vadr
            v = self._root_views = (d.qpos[qa:qa + 3], d.qpos[qa + 3:qa + 7], d.qvel[va + 3:va + 6], d.qacc[va:va + 3],
                                    d.qacc[va + 3:va + 6], self._R.reshape(3, 3))
        p, q, w, a, al, R = v
        if mocap_due:
            self.mocap.sample(k, p, q)
        if imu_due:
            mujoco.mju_quat2Mat(self._R, q)
            if self._imu_offset_any:
                r = self.imu_offset
                a = a + R @ (np.cross(al, r) + np.cross(w, np.cross(w, r)))
            self.imu.sample(k, q, w.copy(), R.T @ (a - self.gravity))

    def _check_end(self) -> None:
        d, qa, va = self.data, self.root_qadr, self.root_vadr
        code = state_check(d.qpos, d.qvel, qa, va, self._p0, self._max_speed, self._max_rate, self._max_dist,
                           self.fixed_body)
        # MuJoCo resets the data (time back to 0) when it meets a bad qpos/qvel/qacc: a clock that
        # does not match the step count means that happened (cheaper than reading the warnings)
        if code == 1 or abs(d.time - self._time0 - self.step_count * self.dt_s) > 0.5 * self.sub_dt_s:
            last = f' (MuJoCo: {MUJOCO_WARNINGS[-1]})' if MUJOCO_WARNINGS else ''
            self.end_reason, self.end_detail = END_NAN, f'non-finite state at t = {self.time_s:.3f} s{last}'
            return
        if code == 2:
            v = d.qvel[va:va + 3]
            w = d.qvel[va + 3:va + 6]
            p = d.qpos[qa:qa + 3]
            sp, rt, ds = math.sqrt(v @ v), math.sqrt(w @ w), math.sqrt(float((p - self._p0) @ (p - self._p0)))
            if sp > self._max_speed or rt > self._max_rate or ds > self._max_dist:
                self.end_reason = END_RUNAWAY
                self.end_detail = (f'runaway state at t = {self.time_s:.3f} s: speed {sp:.3g} m/s (max {self._max_speed}), '
                                   f'body rate {rt:.3g} rad/s (max {self._max_rate}), distance {ds:.3g} m (max {self._max_dist})')
                return
        if self.end_on_ground and d.ncon > 0:
            self.end_reason = END_GROUND
            self.end_detail = f'ground contact at t = {self.time_s:.3f} s (height {d.qpos[qa + 2]:.3f} m)'
            return
        if self.step_count >= self.n_steps:
            self.end_reason, self.end_detail = END_DURATION, f'duration {self.scenario.duration_s:g} s reached'

    # ------------------------------------------------------------ stepping
    def want_strips(self, flag: bool) -> None:
        """Ask for per-strip aero outputs in the next step (the message layer does this when due)."""
        self._want_strips = flag

    def step(self) -> str | None:
        """Advance one simulator step (`substeps` MuJoCo steps, each with its aerodynamics). Returns
        the end reason once the run has ended (then it does nothing)."""
        if self.end_reason is not None:
            return self.end_reason
        if self.timing is not None:
            return self._step_timed()
        if self._compiled is None:
            return self._step_python()
        while self._next_cmd_step < len(self._steps) and self._steps[self._next_cmd_step][0] <= self.step_count:
            self.set_commands(self._steps[self._next_cmd_step][1])
            self._next_cmd_step += 1
        if not self.wind_model.steady:
            self.wind = self.wind_model.wind(self.time_s)
        self._run_compiled()
        self.step_count += 1
        self._sample_sensors()
        self._check_end()
        return self.end_reason

    def _run_compiled(self) -> None:
        """The substeps and the wake update in one compiled call (kinematics.simulator_step), then the
        drive objects, the last AeroResult and the wake delays updated from its arrays."""
        (fns, m_addr, d_addr, n), mid, tail = self._compiled
        drv = self._drive_arrays
        cmds, c_cmd, s_cmd = self.commands, drv[2], drv[10]
        for i, name in self._c_cmd_names:
            c_cmd[i] = cmds[name]
        for i, name in self._s_cmd_names:
            s_cmd[i] = cmds[name]
        strip_from = 0 if self.record_strips else (n - 1 if self._want_strips else n)
        wind = self._wind_buf
        wind[:] = self.wind                      # the same array every call (see _compiled_entry)
        fn = self._step_fn
        if fn is None:
            fn = self._compiled_entry(fns, m_addr, d_addr, n, strip_from, *mid, wind, *tail)
        last_strip = fn(fns, m_addr, d_addr, n, strip_from, *mid, wind, *tail)
        ck, cf, sv, sv_last = drv[0], drv[1], drv[9], drv[14]
        for ci, (kin, fr) in enumerate(self._crank_objs):
            _a, _m, kin.theta_rad, kin.phi_rad, kin.phi_dot_rad_s, kin.phi_ddot_rad_s2 = ck[ci].tolist()
            fr.value, fr.rate = float(cf[ci, 0]), float(cf[ci, 4])
        for i, (lim, last) in enumerate(self._servo_objs):
            lim.value, lim.rate = float(sv[i, 0]), float(sv[i, 4])
            last[0] = float(sv_last[i])
        res_s, res_t = self._res_strip, self._res_tot
        if res_s._derived:
            res_s._overwritten()
        if res_t._derived:
            res_t._overwritten()
        self.aero = res_s if last_strip else res_t
        delays = self._wake_hist[4]
        for g, w in enumerate(self._wake_lists):
            w[5] = float(delays[g])

    def _compiled_entry(self, *args):
        """simulator_step's compiled entry point for these argument types (skips numba's type
        dispatch, a few us per call with ~90 arrays; every argument is the same object or type each
        call, the wind copied into one buffer), else the dispatcher itself."""
        fn = simulator_step
        try:
            sig = tuple(simulator_step.typeof_pyval(a) for a in args)
            simulator_step.compile(sig)          # loads the cached code (or compiles it); runs nothing
            cres = simulator_step.overloads.get(sig)
            if cres is not None:
                fn = cres.entry_point
        except Exception:                        # numba internals changed: keep the dispatcher
            fn = simulator_step
        self._step_fn = fn
        return fn

    def _step_python(self) -> str | None:
        """step() in Python (fixed-body mode; the reference the compiled step is checked against)."""
        m, d = self.model, self.data
        while self._next_cmd_step < len(self._steps) and self._steps[self._next_cmd_step][0] <= self.step_count:
            self.set_commands(self._steps[self._next_cmd_step][1])
            self._next_cmd_step += 1
        if not self.wind_model.steady:
            self.wind = self.wind_model.wind(self.time_s)
        want = self._want_strips
        for i in range(self.substeps):
            self._want_strips = want and i == self.substeps - 1
            self._apply_drives()
            if self.fixed_body:
                self._set_root(self.time_s + i * self.sub_dt_s)
            mujoco.mj_step1(m, d)
            self._aerodynamics()
            mujoco.mj_step2(m, d)
            self._advance_drives()
            self._accelerations()
        self._want_strips = want
        self._update_wake()
        self.step_count += 1
        if self.fixed_body:
            self._set_root(self.time_s)          # the held state exactly, for sensors and ground truth
        self._sample_sensors()
        self._check_end()
        return self.end_reason

    def enable_timing(self) -> dict:
        """Accumulate wall time per part of the step (s) in the returned dict (for `flap bench sim`).
        Compiled step: 'compiled' (substeps + wake in the one compiled call, with the drive objects'
        update) and 'sensors' (commands, sensors, end check); Python step (fixed body): 'mujoco',
        'aero', 'drives', 'wake', 'sensors'."""
        self.timing = {'compiled': 0.0, 'mujoco': 0.0, 'aero': 0.0, 'drives': 0.0, 'wake': 0.0, 'sensors': 0.0,
                       'steps': 0}
        return self.timing

    def _step_timed(self) -> str | None:
        """step() with the split measured (same operations in the same order)."""
        pc, T, m, d = time.perf_counter, self.timing, self.model, self.data
        if self._compiled is not None:
            t0 = pc()
            while self._next_cmd_step < len(self._steps) and self._steps[self._next_cmd_step][0] <= self.step_count:
                self.set_commands(self._steps[self._next_cmd_step][1])
                self._next_cmd_step += 1
            if not self.wind_model.steady:
                self.wind = self.wind_model.wind(self.time_s)
            t1 = pc()
            self._run_compiled()
            t2 = pc()
            self.step_count += 1
            self._sample_sensors()
            self._check_end()
            t3 = pc()
            T['compiled'] += t2 - t1
            T['sensors'] += (t3 - t2) + (t1 - t0)
            T['steps'] += 1
            return self.end_reason
        t0 = pc()
        while self._next_cmd_step < len(self._steps) and self._steps[self._next_cmd_step][0] <= self.step_count:
            self.set_commands(self._steps[self._next_cmd_step][1])
            self._next_cmd_step += 1
        if not self.wind_model.steady:
            self.wind = self.wind_model.wind(self.time_s)
        want = self._want_strips
        t_loop = pc()
        for i in range(self.substeps):
            self._want_strips = want and i == self.substeps - 1
            t1 = pc()
            self._apply_drives()
            if self.fixed_body:
                self._set_root(self.time_s + i * self.sub_dt_s)
            t2 = pc()
            mujoco.mj_step1(m, d)
            t3 = pc()
            self._aerodynamics()
            t4 = pc()
            mujoco.mj_step2(m, d)
            t5 = pc()
            self._advance_drives()
            t6 = pc()
            self._accelerations()
            t7 = pc()
            T['drives'] += (t2 - t1) + (t6 - t5)
            T['mujoco'] += (t3 - t2) + (t5 - t4)
            T['aero'] += (t4 - t3) + (t7 - t6)
        self._want_strips = want
        t8 = pc()
        self._update_wake()
        t9 = pc()
        self.step_count += 1
        if self.fixed_body:
            self._set_root(self.time_s)
        self._sample_sensors()
        self._check_end()
        t10 = pc()
        T['wake'] += t9 - t8
        T['sensors'] += (t10 - t9) + (t_loop - t0)
        T['steps'] += 1
        return self.end_reason

    def run(self, steps: int) -> str | None:
        """step() up to `steps` times or until the run ends."""
        for _ in range(steps):
            if self.step() is not None:
                break
        return self.end_reason

    def abort(self, reason: str = '') -> None:
        """End the run now with END_ABORTED (e.g. lockstep timeout)."""
        if self.end_reason is None:
            self.end_reason, self.end_detail = END_ABORTED, reason or 'aborted'

    # ------------------------------------------------------------ state
    def true_state(self) -> TrueState:
        """Ground truth of the root now (analysis only)."""
        d, qa, va = self.data, self.root_qadr, self.root_vadr
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, d.qpos[qa + 3:qa + 7])
        return TrueState(self.time_ns, d.qpos[qa:qa + 3].copy(), R.reshape(3, 3), d.qvel[va:va + 3].copy(),
                         d.qvel[va + 3:va + 6].copy(), d.qacc[va:va + 3].copy(), d.qacc[va + 3:va + 6].copy())

    def joint_positions(self) -> tuple[list, np.ndarray, np.ndarray]:
        """(names, positions rad, velocities rad/s) of every joint but the root's."""
        return self.joint_names, self.data.qpos[self._joint_qadr].copy(), self.data.qvel[self._joint_vadr].copy()

    def qpos_from_pose(self, position_m, q_xyzw, joints: dict | None = None) -> np.ndarray:
        """A qpos vector of this model from a root pose and {joint name: angle} (for rendering)."""
        q = self.model.qpos0.copy()
        qa = self.root_qadr
        q[qa:qa + 3] = position_m
        q[qa + 3:qa + 7] = [q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]]
        for n, v in (joints or {}).items():
            j = self.model.joint(n).id
            q[self.model.jnt_qposadr[j]] = v
        return q
