"""The paper's tasks and the torque + thrust action for flap_sim's Gymnasium environment.

    import gymnasium, flap_tools.gym             # registers flap_tools/Task-v0 (and flap_sim/Hover-v0)
    env = gymnasium.make('flap_tools/Task-v0', task='v_circle')                  # actuator commands
    env = gymnasium.make('flap_tools/Task-v0', task='hover', action='torque')    # torque + thrust

task: a name of config/tasks.yaml (flap_control.tasks): the reference, its duration (the
truncation) and its scenario (config/scenarios/<task>.yaml, or attitude_<task>.yaml for an attitude
task; `scenario=` picks another). Position tasks are scored on |p - p_d|, attitude tasks on Psi.
action='torque': the action is (tau_x, tau_y, tau_z) in the attitude controllers' torque units
(body FLU) and the thrust acceleration a_T (m/s^2), turned into the actuator commands by
config/control.yaml's allocation (flap_control.allocation, the attitude node's) and thrust-to-frequency
map (flap_control.thrust); the bounds are where the allocation saturates and the robot's frequency
band. It lives here because flap_sim must not import flap_control.
"""
from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium import spaces

from flap_msgs_py.config import ConfigError, config_path
from flap_msgs_py.contract import ACTUATOR_JOINTS, JOINT_FLAP_FREQUENCY
from flap_sim.gym import FlapEnv


class TaskReference:
    """flap_sim.gym's reference protocol for a flap_control Task started at the simulator's start pose."""

    def __init__(self, task):
        self.task = task
        self.kind = task.kind
        self.duration_s = float(task.duration_s)
        self._zero = np.zeros(3)

    def setpoint(self, t_s: float):
        t = self.task
        if self.kind == 'position':
            sp = t.position(t_s)
            return sp.p_d, sp.v_d, t.R0
        return t.p0, self._zero, t.attitude(t_s).R_d


def task_scenario(task: str) -> str:
    """The scenario of config/scenarios/ that flies `task` (the bench's naming)."""
    for name in (task, f'attitude_{task}'):
        try:
            config_path(name, 'scenarios')
            return name
        except ConfigError:
            continue
    from flap_sim.gym import load_gym_settings
    return load_gym_settings()['scenario']


class TorqueThrustAction(gymnasium.ActionWrapper):
    """Action (tau_x, tau_y, tau_z, a_T) -> the four actuator commands (module docstring)."""

    def __init__(self, env, control_config=None):
        super().__init__(env)
        from flap_control.allocation import load_allocation
        from flap_control.params import build_params, load_all
        from flap_control.robot_params import load_robot_params
        from flap_control.thrust import ThrustToFrequency
        gains = build_params('attitude_node', load_all(control_config)['attitude_node']).allocation
        rp = load_robot_params(env.unwrapped.robot)
        self.allocation = load_allocation(rp, gains)      # the robot's own mapping (config/robots, allocation:)
        self.thrust = ThrustToFrequency(rp.f_hover_hz, rp.f_min_hz, rp.f_max_hz, rp.g_m_s2)
        self.a_hover = rp.g_m_s2
        # per axis, the torque that saturates the channels answering it (0: an axis no channel answers)
        bound = [0.0, 0.0, 0.0]
        for c in self.allocation.channels:
            if c.gain != 0.0:
                bound[c.axis] = max(bound[c.axis], abs(c.limit / c.gain))
        a_lo, a_hi = (rp.g_m_s2 * f / rp.f_hover_hz for f in (rp.f_min_hz, rp.f_max_hz))
        self.action_space = spaces.Box(np.array([-bound[0], -bound[1], -bound[2], a_lo], dtype=np.float32),
                                       np.array([bound[0], bound[1], bound[2], a_hi], dtype=np.float32),
                                       dtype=np.float32)

    def action(self, action):
        a = np.asarray(action, dtype=float).reshape(-1)
        cmds = self.allocation(a[:3])
        cmds[JOINT_FLAP_FREQUENCY] = self.thrust((0.0, 0.0, float(a[3])))
        return np.array([cmds[n] for n in ACTUATOR_JOINTS], dtype=np.float32)


def make_task_env(task: str = 'hover', action: str = 'actuators', scenario=None, control_config=None,
                  tasks_config=None, **kwargs):
    """FlapEnv flying `task` (config/tasks.yaml), with action 'actuators' or 'torque' (module docstring);
    other keyword arguments go to flap_sim.gym.FlapEnv."""
    from flap_control.tasks import make_task
    if action not in ('actuators', 'torque'):
        raise ValueError(f"flap_tools.gym: action {action!r}: use 'actuators' or 'torque'")
    make_task(task, path=tasks_config)          # an unknown name fails here, with the names it knows

    def reference(sim):
        st = sim.scenario.raw['start']
        from flap_msgs_py.conversions import rot_from_euler_zyx
        return TaskReference(make_task(task, R0=rot_from_euler_zyx(*st['rpy']), p0=st['position'], path=tasks_config))

    env = FlapEnv(scenario=scenario or task_scenario(task), reference=reference,
                  duration_s=kwargs.pop('duration_s', None) or make_task(task, path=tasks_config).duration_s, **kwargs)
    return TorqueThrustAction(env, control_config) if action == 'torque' else env


def register() -> None:
    """Register flap_tools/Task-v0 (once)."""
    if 'flap_tools/Task-v0' not in gymnasium.registry:
        gymnasium.register(id='flap_tools/Task-v0', entry_point=make_task_env)


register()
