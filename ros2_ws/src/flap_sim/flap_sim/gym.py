"""Gymnasium environment of the simulator: the agent is the controller.

    import gymnasium, flap_sim.gym               # registers flap_sim/Hover-v0
    env = gymnasium.make('flap_sim/Hover-v0')    # scenario hover: hold the start pose, 10 s
    obs, info = env.reset(seed=1)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

One step is one controller period (config/gym.yaml control_period, 10 ms = 10 simulator steps of
1 ms): the action is held over it, and the observation holds the newest sensor samples a controller
has at the tick (IMU at 1 kHz, pose at 100 Hz with its latency), as float32 (OBS_LAYOUT):

    0:3   gyro, rad/s (body FLU)            3:6   accelerometer specific force, m/s^2 (body)
    6:10  IMU orientation, quaternion x y z w (world from body)
    10:13 pose position, m (world ENU)      13:17 pose orientation, quaternion x y z w
    17:20 reference position p_d, m         20:23 reference velocity v_d, m/s
    23:27 reference attitude R_d, quaternion x y z w
    27:30 gyro, mean of the IMU samples of the step, rad/s (the flapping shakes the body at the flapping
          frequency; one sample per 10 ms aliases that, the mean filters it like a rate filter would)
    30:33 accelerometer, mean of the IMU samples of the step, m/s^2

Before the first pose sample arrives the pose block holds the scenario's start pose. The action is
the four actuator commands in flap_msgs_py.contract.ACTUATOR_JOINTS order (wing_bias_left rad,
wing_bias_right rad, rudder rad, flap_frequency Hz), bounded by the robot's servo ranges and crank
frequency range; values outside are clipped. The reward is the task's error (config/gym.yaml
reward). A run that ends on a failure EndReason (ground contact, runaway, non-finite state, MuJoCo
reset) terminates; the reference's duration truncates. reset(seed=s) builds a new Simulator whose
scenario seed is drawn from the environment's seeded generator, so a seed fixes the episode.

The reference is any object with `duration_s` and `setpoint(t_s) -> (p_d, v_d, R_d)` (world, m,
m/s, 3x3) and `kind` ('position': the cost is the position error; 'attitude': the attitude error).
HoldStart, the default, holds the start pose for the scenario's duration; the paper's tasks and the
torque + thrust action through the control stack's allocation are in flap_tools.gym (flap_sim
does not import flap_control).
"""
from __future__ import annotations

import math

import gymnasium
import mujoco
import numpy as np
from gymnasium import spaces

from flap_msgs_py.config import Field, config_path, load_config
from flap_msgs_py.contract import ACTUATOR_JOINTS, JOINT_FLAP_FREQUENCY
from flap_msgs_py.conversions import rot_from_euler_zyx

from .robot import load_robot
from .scenario import load_scenario, load_sim_settings
from .simulator import EndReason, Simulator

GYM_SCHEMA = {
    'control_period': Field(float, unit='s', range=(1e-4, 10.0)),
    'scenario': Field(str),
    'reward': {
        'position_weight': Field(float, range=(0.0, None), doc='per m of |p - p_d|'),
        'attitude_weight': Field(float, range=(0.0, None), doc='per unit of Psi(R_d, R)'),
        'cost_cap': Field(float, range=(0.0, None), doc='largest cost of one step; per step not flown'),
    },
    'tune_hover_pd': {                  # flap_tools.examples.tune_hover_pd
        'k_p': Field(float, range=(0.0, None), doc='1/s^2'),
        'k_v': Field(float, range=(0.0, None), doc='1/s'),
        'rate_time_constant': Field(float, unit='s', range=(0.0, 100.0)),
        'k_R': Field(float, range=(0.0, None)),
        'k_Omega': Field(float, range=(0.0, None)),
        'spread': Field(float, range=(0.0, 10.0)),
        'evaluations': Field(int, range=(0, 100000)),
        'episodes': Field(int, range=(1, 1000)),
        'episode_duration': Field(float, unit='s', range=(0.01, 3600.0)),
    },
}
OBS_LAYOUT = {'gyro': slice(0, 3), 'accel': slice(3, 6), 'imu_quat': slice(6, 10), 'position': slice(10, 13),
              'pose_quat': slice(13, 17), 'p_d': slice(17, 20), 'v_d': slice(20, 23), 'q_d': slice(23, 27),
              'gyro_mean': slice(27, 30), 'accel_mean': slice(30, 33)}
OBS_SIZE = 33
FAILURE_REASONS = (EndReason.GROUND, EndReason.NAN, EndReason.RUNAWAY, EndReason.PHYSICS_RESET, EndReason.ABORTED)


def load_gym_settings(path=None) -> dict:
    """config/gym.yaml (checked)."""
    return load_config(config_path(str(path or 'gym.yaml')), GYM_SCHEMA, section='gym')


def quat_xyzw(R: np.ndarray) -> np.ndarray:
    """Quaternion (x, y, z, w), w >= 0, of a rotation matrix."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).reshape(9))
    if q[0] < 0.0:
        q = -q
    return np.array([q[1], q[2], q[3], q[0]])


def attitude_error(R_d: np.ndarray, R: np.ndarray) -> float:
    """Psi = tr(I - R_d^T R) / 2 (docs/model.md), 0 (aligned) .. 2 (upside down)."""
    return 0.5 * (3.0 - float(np.trace(R_d.T @ R)))


class HoldStart:
    """Reference: the start pose (position and attitude), for `duration_s`; cost on the position."""

    kind = 'position'

    def __init__(self, p0, R0, duration_s: float):
        self.p0, self.R0, self.duration_s = np.asarray(p0, dtype=float), np.asarray(R0, dtype=float), float(duration_s)
        self._v = np.zeros(3)

    def setpoint(self, t_s: float):
        return self.p0, self._v, self.R0


class FlapEnv(gymnasium.Env):
    """The simulator as a Gymnasium environment (module docstring).

    scenario: name, path, dict or Scenario (default config/gym.yaml scenario); reference: an object
    with kind / duration_s / setpoint(t) (default HoldStart of the scenario's start pose and
    duration), or a callable(sim) -> such an object, called at each reset with the new Simulator;
    control_period_s / duration_s: overrides; sensor_noise: overrides the scenario's; settings: the
    contents of config/gym.yaml (default: read it)."""

    metadata = {'render_modes': []}

    def __init__(self, scenario=None, reference=None, control_period_s: float | None = None,
                 duration_s: float | None = None, sensor_noise: bool | None = None, settings: dict | None = None,
                 render_mode=None):
        self.settings = cfg = settings if settings is not None else load_gym_settings()
        sc = load_scenario(scenario if scenario is not None else cfg['scenario'])
        if sc.raw['fixed_body']:
            raise ValueError(f'flap_sim.gym: scenario {sc.name!r} holds the body fixed; the environment needs free flight')
        changes = {'attitude_controller': '', 'trajectory_controller': ''}
        if sensor_noise is not None:
            changes['sensor_noise'] = bool(sensor_noise)
        self.scenario = sc.with_(**changes)
        self.robot = load_robot(self.scenario.raw['robot'])
        self.sim_settings = load_sim_settings(scenario=self.scenario)
        self._reference_arg = reference
        self._duration_override = duration_s
        dt = self.robot.timestep_s
        period = control_period_s if control_period_s is not None else cfg['control_period']
        self.steps_per_action = max(1, int(round(period / dt)))
        self.control_period_s = self.steps_per_action * dt
        names = self.robot.command_names
        missing = [n for n in ACTUATOR_JOINTS if n not in names]
        if missing:
            raise ValueError(f'flap_sim.gym: robot {self.robot.name!r} has no actuator command {missing}; '
                             f'the environment drives {list(ACTUATOR_JOINTS)}')
        lo, hi = [], []
        for n in ACTUATOR_JOINTS:
            if n == JOINT_FLAP_FREQUENCY:
                r = next(c.frequency_range_hz for c in self.robot.cranks if c.command == n)
            else:
                r = next(s.range for s in self.robot.servos if s.command == n)
            lo.append(r[0])
            hi.append(r[1])
        self.action_space = spaces.Box(np.array(lo, dtype=np.float32), np.array(hi, dtype=np.float32), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (OBS_SIZE,), dtype=np.float32)
        self.render_mode = render_mode
        self.sim: Simulator | None = None
        self.reference = None
        self._obs = np.zeros(OBS_SIZE)
        self._imu_sum, self._imu_n = np.zeros(6), 0
        rw = cfg['reward']
        self._w_p, self._w_att, self._cap = rw['position_weight'], rw['attitude_weight'], rw['cost_cap']

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        sim_seed = int(self.np_random.integers(0, 2**31 - 1))
        sc = self.scenario.with_(seed=sim_seed)
        ref = self._reference_arg
        if ref is not None and not callable(getattr(ref, 'setpoint', None)):
            ref = None      # a factory: called below with the simulator
        duration = self._duration_override
        if duration is None:
            duration = (ref.duration_s if ref is not None else sc.duration_s)
        self.sim = sim = Simulator(robot=self.robot, scenario=sc.with_(duration_s=duration), settings=self.sim_settings)
        if ref is None and self._reference_arg is not None:
            ref = self._reference_arg(sim)
        start = sc.raw['start']
        p0, R0 = np.asarray(start['position'], dtype=float), rot_from_euler_zyx(*start['rpy'])
        self.reference = ref if ref is not None else HoldStart(p0, R0, duration)
        obs = self._obs
        obs[:] = 0.0
        self._imu_sum[:], self._imu_n = 0.0, 0
        obs[OBS_LAYOUT['position']] = p0
        obs[OBS_LAYOUT['pose_quat']] = quat_xyzw(R0)
        self._take_samples()
        if self._imu_n:
            obs[27:33] = self._imu_sum / self._imu_n
        self._set_reference(0.0)
        return obs.astype(np.float32), self._info(0.0, 0.0)

    def step(self, action):
        sim = self._begin_action(action)
        for _ in range(self.steps_per_action):
            if sim.step() is not None:
                self._take_samples()
                break
            self._take_samples()
        return self._finish_action()

    # ------------------------------------------------------------------ internals
    def _begin_action(self, action) -> Simulator:
        """The action (clipped) into the simulator's commands; the step's IMU means start."""
        sim = self.sim
        if sim is None:
            raise RuntimeError('flap_sim.gym: call reset() before step()')
        a = np.clip(np.asarray(action, dtype=float).reshape(-1), self.action_space.low, self.action_space.high)
        sim.set_commands(dict(zip(ACTUATOR_JOINTS, a.tolist())))
        self._imu_sum[:] = 0.0
        self._imu_n = 0
        return sim

    def _finish_action(self):
        """After the step's simulator steps (each followed by _take_samples): (obs, reward,
        terminated, truncated, info)."""
        sim = self.sim
        t = sim.time_s
        if self._imu_n:
            self._obs[27:33] = self._imu_sum / self._imu_n
        self._set_reference(t)
        reason = sim.end_reason
        failed = reason in FAILURE_REASONS
        st = sim.true_state()
        p_d, _v, R_d = self.reference.setpoint(t)
        e_p = float(np.linalg.norm(st.position_m - p_d))
        psi = attitude_error(R_d, st.R)
        cost = self._w_p * e_p if self.reference.kind == 'position' else self._w_att * psi
        reward = -min(cost, self._cap) if math.isfinite(cost) else -self._cap
        if failed:
            left = max(0, sim.n_steps - sim.step_count)
            reward -= self._cap * math.ceil(left / self.steps_per_action)
        obs = self._obs
        if not np.all(np.isfinite(obs)):
            obs = np.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0)
        info = self._info(e_p, psi)
        return obs.astype(np.float32), float(reward), bool(failed), bool(reason == EndReason.DURATION), info

    def _take_samples(self) -> None:
        sim, obs = self.sim, self._obs
        k = sim.step_count
        for _stamp, gyro, acc, q in sim.imu.pop_ready(k):
            obs[0:3], obs[3:6], obs[6:10] = gyro, acc, q
            self._imu_sum[0:3] += gyro
            self._imu_sum[3:6] += acc
            self._imu_n += 1
        for _stamp, p, q in sim.mocap.pop_ready(k):
            obs[10:13], obs[13:17] = p, q

    def _set_reference(self, t_s: float) -> None:
        p_d, v_d, R_d = self.reference.setpoint(t_s)
        obs = self._obs
        obs[17:20], obs[20:23], obs[23:27] = p_d, v_d, quat_xyzw(R_d)

    def _info(self, e_p: float, psi: float) -> dict:
        sim = self.sim
        return {'t_s': sim.time_s, 'end_reason': sim.end_reason.value if sim.end_reason else '',
                'end_detail': sim.end_detail, 'position_error_m': e_p, 'attitude_error': psi, 'seed': sim.seed}


def register() -> None:
    """Register flap_sim/Hover-v0 (once)."""
    if 'flap_sim/Hover-v0' not in gymnasium.registry:
        gymnasium.register(id='flap_sim/Hover-v0', entry_point=FlapEnv,
                           vector_entry_point='flap_sim.gym_vector:BatchFlapVectorEnv')


register()
