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

Steps 1-5 of all substeps and the wake update run in one compiled call (step.CompiledStep, which
calls mj_step1 / mj_step2 / mj_rnePostConstraint through their C addresses); step.reference_step
(used in fixed-body mode) does the same operations in the same order on the same state (the drives'
and the wake's named arrays), and tests/sim/test_simulator.py checks the two give the same state bit
for bit. The parts are built in build.py.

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
from enum import StrEnum

import mujoco
import numpy as np

from flap_msgs_py.conversions import merge_joint_values, rot_from_euler_zyx

from .build import (build_aero, build_drives, build_surfaces, build_wake, check_commands, command_schedule,
                    initial_commands, refresh_accelerations, root_indices, set_initial_state)
from .kinematics import state_check
from .robot import RobotDescription, build_model, load_robot
from .scenario import Scenario, check_start_state, load_scenario, load_sim_settings, scenario_from_dict
from .sensors import ImuSensor, MocapSensor
from .step import CompiledStep, reference_step
from .wind import WindModel


class EndReason(StrEnum):
    """Why a run ended; its value is the text written to bags, status messages and result files."""
    DURATION = 'duration'            # success
    GROUND = 'ground_contact'
    NAN = 'nan_state'
    RUNAWAY = 'runaway'
    PHYSICS_RESET = 'physics_reset'  # MuJoCo met a bad qpos/qvel/qacc and reset its data
    ABORTED = 'aborted'


SUCCESS_REASONS = (EndReason.DURATION,)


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
# The warnings after which MuJoCo has reset mjData (mj_resetData: the robot back at the model's
# origin, time 0): a run that goes on after one is no longer the robot's.
RESET_WARNINGS = tuple(int(getattr(mujoco.mjtWarning, n)) for n in ('mjWARN_BADQPOS', 'mjWARN_BADQVEL', 'mjWARN_BADQACC'))


def _mujoco_warning(text: str) -> None:
    """MuJoCo's warnings go to the 'flap_sim.mujoco' logger (instead of MUJOCO_LOG.TXT in the cwd)."""
    MUJOCO_WARNINGS.append(text)
    del MUJOCO_WARNINGS[:-20]
    _LOG.warning('MuJoCo: %s', text)


def _scenario(scenario, robot, seed: int | None) -> Scenario:
    if scenario is None:
        name = robot.name if isinstance(robot, RobotDescription) else (robot or 'default')
        sc = scenario_from_dict({'name': 'default', 'robot': name, 'duration': 1e6}, '<default scenario>')
    else:
        sc = load_scenario(scenario)
    return sc.with_(seed=seed) if seed is not None else sc


class Simulator:
    """MuJoCo robot + aerodynamics for one scenario.

    robot: RobotDescription, a robot name/path, or None (the scenario's robot); scenario: Scenario,
    name/path, dict (the `scenario:` mapping) or None (a long default run); seed: overrides the
    scenario's seed; aero_params: an AeroParams (default config/aero.yaml, with the scenario's
    strip_velocity override); settings: config/sim.yaml contents (default: read it).

    Use: `set_commands({name: value})`, `step()` (returns the EndReason or None), `time_ns`,
    `true_state()`, `aero` (last AeroResult), `drives` (drives.Drives), `wake` (kinematics.Wake).
    """

    def __init__(self, robot=None, scenario=None, seed: int | None = None, aero_params=None, settings: dict | None = None):
        if mujoco.get_mju_user_warning() is None:
            mujoco.set_mju_user_warning(_mujoco_warning)
        self.scenario = sc = _scenario(scenario, robot, seed)
        self.seed = sc.seed
        self.robot = robot if isinstance(robot, RobotDescription) else load_robot(robot or sc.raw['robot'])
        check_commands(self.robot, sc)       # before the model is built: a misspelt name fails at once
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
        self.step_count = 0
        self.n_steps = int(round(sc.duration_s / self.dt_s))
        self.end_reason: EndReason | None = None
        self.end_detail = ''
        # RNG streams: mocap, imu, wind (independent, fixed by the seed)
        r_mocap, r_imu, r_wind = (np.random.Generator(np.random.PCG64(s))
                                  for s in np.random.SeedSequence(self.seed).spawn(3))

        self.root = root_indices(m, self.robot)
        self.joint_names = self.root.joint_names
        self.gravity = np.array(m.opt.gravity)
        self._imu_offset_any = bool(np.any(self.root.imu_offset))
        self.command_names = self.robot.command_names
        self.commands = initial_commands(self.robot, sc)
        self._schedule, self._next_scheduled = command_schedule(sc, self.dt_s), 0
        self.drives = build_drives(self.robot, m, self.commands, raw['start']['flapping'])
        self.aero_params, self.strip_geometry, self.aero_system = build_aero(self.robot, sc, aero_params)
        self.kinematics = self.aero_system.new_kinematics(batch=1)   # views into the kernel's input
        self.surfaces = build_surfaces(self.robot, m, d, self.kinematics)
        self.surface_names = self.surfaces.names
        self.wake = build_wake(self.robot, self.aero_params, self.dt_s)
        self.aero = None                            # last AeroResult
        self._want_strips = False
        self.record_strips = False                  # True: per-strip outputs every step (studies)
        self.timing = None                          # enable_timing(): per-part wall time

        self.wind_model = WindModel(raw['wind'], r_wind, self.dt_s)
        self.wind = self.wind_model.wind(0.0).copy()
        noise = bool(raw['sensor_noise'])
        self.mocap = MocapSensor(self.settings['sensors']['mocap'], self.dt_s, r_mocap, noise)
        self.imu = ImuSensor(self.settings['sensors']['imu'], self.dt_s, r_imu, noise)
        end = self.settings['end']
        self._max_speed, self._max_rate, self._max_dist = end['max_speed'], end['max_rate'], end['max_distance']

        st = raw['start']
        self._p0 = np.asarray(st['position'], dtype=float)
        self._R0 = rot_from_euler_zyx(*st['rpy'])
        self._v0 = np.asarray(st['velocity'], dtype=float)
        self._w0_body = np.asarray(st['angular_velocity'], dtype=float)
        check_start_state(sc, self.settings['start_limits'])
        set_initial_state(self)
        self._warnings = d.warning.number            # MuJoCo's warning counters (a view)
        self._R = np.zeros(9)
        qa, va = self.root.qadr, self.root.vadr      # views into MjData (fixed for the model's life)
        self._root_views = (d.qpos[qa:qa + 3], d.qpos[qa + 3:qa + 7], d.qvel[va + 3:va + 6], d.qacc[va:va + 3],
                            d.qacc[va + 3:va + 6], self._R.reshape(3, 3))
        self._sample_sensors()
        self._compiled = None                       # fixed-body mode: the reference step (hold_root)
        if not self.fixed_body:
            try:
                self._compiled = CompiledStep(self)
            except (AttributeError, OSError, RuntimeError, ValueError) as exc:   # no MjData._address, no libmujoco
                _LOG.warning('flap_sim: compiled step unavailable (%s): using the Python step', exc)

    # ------------------------------------------------------------ time, commands, drives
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
        f = self.drives.cranks.freq.value
        return float(f[0]) if f.shape[0] else 0.0

    def servo_value(self, name: str) -> float:
        """Current (slew-limited) output of a servo by its name."""
        for i, s in enumerate(self.robot.servos):
            if s.name == name:
                return float(self.drives.servos.out.value[i])
        raise KeyError(f'no servo {name!r}; servos: {[s.name for s in self.robot.servos]}')

    def stroke_angles(self) -> dict:
        """{crank name: phi (rad)}: the crank strokes now."""
        return dict(zip((c.name for c in self.robot.cranks), self.drives.cranks.phi.tolist()))

    @property
    def induced_velocity(self) -> np.ndarray:
        """u_i produced at the last step (world, m/s)."""
        return self.wake.induced

    @property
    def wake_delay_s(self) -> float:
        """Current wake delay (s) of the first receiving group (inf: no induced flow at the tails yet)."""
        return float(self.wake.delay[0]) if self.wake.delay.shape[0] else math.inf

    @property
    def tail_induced_velocity(self) -> np.ndarray:
        """Delayed induced velocity the receiving surfaces see now (world, m/s)."""
        return self.wake.u[0] if self.wake.delay.shape[0] else np.zeros(3)

    # ------------------------------------------------------------ stepping
    def want_strips(self, flag: bool) -> None:
        """Ask for per-strip aero outputs in the next step (the message layer does this when due)."""
        self._want_strips = flag

    def step(self) -> EndReason | None:
        """Advance one simulator step (`substeps` MuJoCo steps, each with its aerodynamics). Returns
        the end reason once the run has ended (then it does nothing)."""
        if self.end_reason is not None:
            return self.end_reason
        T = self.timing
        t0 = time.perf_counter() if T is not None else 0.0
        self._begin_step()
        t1 = time.perf_counter() if T is not None else 0.0
        if self._compiled is not None:
            n = self.substeps
            self.aero = self._compiled(self.wind, 0 if self.record_strips else (n - 1 if self._want_strips else n))
        else:
            self.aero = reference_step(self, self._want_strips, T)
        t2 = time.perf_counter() if T is not None else 0.0
        self._end_step()
        if T is not None:
            t3 = time.perf_counter()
            if self._compiled is not None:
                T['compiled'] += t2 - t1
            T['sensors'] += (t3 - t2) + (t1 - t0)
            T['steps'] += 1
        return self.end_reason

    def enable_timing(self) -> dict:
        """Accumulate wall time per part of the step (s) in the returned dict (for `flap bench sim`).
        Compiled step: 'compiled' (substeps + wake in the one compiled call) and 'sensors'
        (commands, sensors, end check); reference step (fixed body): 'mujoco', 'aero', 'drives',
        'wake', 'sensors'."""
        self.timing = {'compiled': 0.0, 'mujoco': 0.0, 'aero': 0.0, 'drives': 0.0, 'wake': 0.0, 'sensors': 0.0,
                       'steps': 0}
        return self.timing

    def run(self, steps: int) -> EndReason | None:
        """step() up to `steps` times or until the run ends."""
        for _ in range(steps):
            if self.step() is not None:
                break
        return self.end_reason

    def abort(self, reason: str = '') -> None:
        """End the run now with EndReason.ABORTED (e.g. lockstep timeout)."""
        if self.end_reason is None:
            self.end_reason, self.end_detail = EndReason.ABORTED, reason or 'aborted'

    # ------------------------------------------------------------ internals
    def _begin_step(self) -> None:
        """The step's part before the physics: scheduled commands, wind, commands into the drives
        (batch.BatchSimulator calls it too, around its own compiled call)."""
        while self._next_scheduled < len(self._schedule) and self._schedule[self._next_scheduled][0] <= self.step_count:
            self.set_commands(self._schedule[self._next_scheduled][1])
            self._next_scheduled += 1
        if not self.wind_model.steady:
            self.wind = self.wind_model.wind(self.time_s)
        cmds, dr = self.commands, self.drives
        for i, c in enumerate(self.robot.cranks):
            dr.cranks.command[i] = cmds[c.command]
            if c.mean_offset is not None:
                dr.cranks.mean[i] = c.mean_rad + c.mean_offset.value(cmds)
            if c.amplitude_offset is not None:
                dr.cranks.amplitude[i] = c.amplitude_rad + c.amplitude_offset.value(cmds)
        for i, s in enumerate(self.robot.servos):
            dr.servos.command[i] = cmds[s.command]

    def _end_step(self) -> None:
        """The step's part after the physics: time, the fixed-body hold, sensors, end checks."""
        self.step_count += 1
        if self.fixed_body:
            self.hold_root(self.time_s)          # the held state exactly, for sensors and ground truth
        self._sample_sensors()
        self._check_end()

    def hold_root(self, t_s: float) -> None:
        """Fixed-body mode: the root on the start pose moved with the start velocity to time t_s."""
        d, qa, va = self.data, self.root.qadr, self.root.vadr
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

    def _sample_sensors(self) -> None:
        k = self.step_count
        imu_due = k % self.imu.period_steps == 0     # = self.imu.due_sample(k)
        mocap_due = k % self.mocap.period_steps == 0
        if not (imu_due or mocap_due):
            return
        p, q, w, a, al, R = self._root_views
        if mocap_due:
            self.mocap.sample(k, p, q)
        if imu_due:
            mujoco.mju_quat2Mat(self._R, q)
            if self._imu_offset_any:
                r = self.root.imu_offset
                a = a + R @ (np.cross(al, r) + np.cross(w, np.cross(w, r)))
            self.imu.sample(k, q, w.copy(), R.T @ (a - self.gravity))

    def _check_end(self) -> None:
        d, qa, va = self.data, self.root.qadr, self.root.vadr
        w = self._warnings
        if w[RESET_WARNINGS[0]] or w[RESET_WARNINGS[1]] or w[RESET_WARNINGS[2]]:
            self.end_reason, self.end_detail = EndReason.PHYSICS_RESET, self._reset_detail()
            return
        code = state_check(d.qpos, d.qvel, qa, va, self._p0, self._max_speed, self._max_rate, self._max_dist,
                           self.fixed_body)
        if code == 1:
            last = f' (MuJoCo: {MUJOCO_WARNINGS[-1]})' if MUJOCO_WARNINGS else ''
            self.end_reason, self.end_detail = EndReason.NAN, f'non-finite state at t = {self.time_s:.3f} s{last}'
            return
        if code == 2:
            v = d.qvel[va:va + 3]
            w = d.qvel[va + 3:va + 6]
            p = d.qpos[qa:qa + 3]
            sp, rt, ds = math.sqrt(v @ v), math.sqrt(w @ w), math.sqrt(float((p - self._p0) @ (p - self._p0)))
            if sp > self._max_speed or rt > self._max_rate or ds > self._max_dist:
                self.end_reason = EndReason.RUNAWAY
                self.end_detail = (f'runaway state at t = {self.time_s:.3f} s: speed {sp:.3g} m/s (max {self._max_speed}), '
                                   f'body rate {rt:.3g} rad/s (max {self._max_rate}), distance {ds:.3g} m (max {self._max_dist})')
                return
        if self.end_on_ground and d.ncon > 0:
            self.end_reason = EndReason.GROUND
            self.end_detail = f'ground contact at t = {self.time_s:.3f} s (height {d.qpos[qa + 2]:.3f} m)'
            return
        if self.step_count >= self.n_steps:
            self.end_reason, self.end_detail = EndReason.DURATION, f'duration {self.scenario.duration_s:g} s reached'

    def _reset_detail(self) -> str:
        """Which MuJoCo warning reset the data, at which degree of freedom (its joint)."""
        m, d = self.model, self.data
        parts = []
        for k in RESET_WARNINGS:
            n = int(d.warning[k].number)
            if n:
                i = int(d.warning[k].lastinfo)
                joint = m.joint(int(m.dof_jntid[i])).name if 0 <= i < m.nv else '?'
                parts.append(f'{mujoco.mjtWarning(k).name} x{n} (last at dof {i}, joint {joint!r})')
        return (f'MuJoCo reset the simulation in the step to t = {self.time_s:.3f} s: {", ".join(parts)}: '
                f'a non-finite or huge (beyond MuJoCo\'s mjMAXVAL) position, velocity or acceleration; '
                f'the state after it is not the robot\'s')

    # ------------------------------------------------------------ state
    def true_state(self) -> TrueState:
        """Ground truth of the root now (analysis only)."""
        d, qa, va = self.data, self.root.qadr, self.root.vadr
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, d.qpos[qa + 3:qa + 7])
        return TrueState(self.time_ns, d.qpos[qa:qa + 3].copy(), R.reshape(3, 3), d.qvel[va:va + 3].copy(),
                         d.qvel[va + 3:va + 6].copy(), d.qacc[va:va + 3].copy(), d.qacc[va + 3:va + 6].copy())

    def snapshot(self) -> dict:
        """A copy of the whole state (MuJoCo data, drives, wake, the aero input with its one-step-old
        accelerations, commands, step count) for restore()."""
        snap = mujoco.MjData(self.model)
        mujoco.mj_copyData(snap, self.model, self.data)
        return {'data': snap, 'drives': _copy_arrays(self.drives), 'wake': _copy_arrays(self.wake),
                'kinematics': _copy_arrays(self.kinematics),
                'commands': dict(self.commands), 'step_count': self.step_count, 'wind': self.wind.copy()}

    def restore(self, snap: dict) -> None:
        """Put the state of snapshot() back in place (the compiled step keeps its views) and resume the run."""
        mujoco.mj_copyData(self.data, self.model, snap['data'])
        _put_arrays(self.drives, snap['drives'])
        _put_arrays(self.wake, snap['wake'])
        _put_arrays(self.kinematics, snap['kinematics'])
        self.commands = dict(snap['commands'])
        self.step_count = snap['step_count']
        self.wind[:] = snap['wind']
        self.end_reason, self.end_detail = None, ''

    def set_root_state(self, position_m, R, velocity_m_s, omega_body_rad_s) -> None:
        """Move the root to a pose (world-from-body R) with a velocity (world) and body rate, keeping
        every other joint's state (the wings' phase and pitch); the runaway distance counts from here."""
        d, qa, va = self.data, self.root.qadr, self.root.vadr
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).reshape(9))
        d.qpos[qa:qa + 3] = position_m
        d.qpos[qa + 3:qa + 7] = q
        d.qvel[va:va + 3] = velocity_m_s
        d.qvel[va + 3:va + 6] = omega_body_rad_s
        self._p0 = np.asarray(position_m, dtype=float).copy()
        refresh_accelerations(self)

    def joint_positions(self) -> tuple[list, np.ndarray, np.ndarray]:
        """(names, positions rad, velocities rad/s) of every joint but the root's."""
        return self.joint_names, self.data.qpos[self.root.joint_qadr].copy(), self.data.qvel[self.root.joint_vadr].copy()

    def qpos_from_pose(self, position_m, q_xyzw, joints: dict | None = None) -> np.ndarray:
        """A qpos vector of this model from a root pose and {joint name: angle} (for rendering)."""
        q = self.model.qpos0.copy()
        qa = self.root.qadr
        q[qa:qa + 3] = position_m
        q[qa + 3:qa + 7] = [q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]]
        for n, v in (joints or {}).items():
            j = self.model.joint(n).id
            q[self.model.jnt_qposadr[j]] = v
        return q


def _copy_arrays(state):
    """Copies of a NamedTuple state's arrays (nested NamedTuples too; scalars as they are)."""
    return type(state)(*(_copy_arrays(v) if hasattr(v, '_fields') else (v.copy() if isinstance(v, np.ndarray) else v)
                         for v in state))


def _put_arrays(state, saved) -> None:
    """Write _copy_arrays' copies back into the state's own arrays (in place)."""
    for v, s in zip(state, saved):
        if hasattr(v, '_fields'):
            _put_arrays(v, s)
        elif isinstance(v, np.ndarray):
            v[...] = s
