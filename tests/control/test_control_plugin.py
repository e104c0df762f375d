"""The plug-in point for user attitude controllers: the example PD controller flies hover in the
embedded runner (real MuJoCo), and a bad plugin is refused with a message naming what is wrong."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flap_msgs_py import contract as C
from flap_msgs_py.config import config_path, read_yaml

from flap_control.examples.pd_attitude import PdAttitude
from flap_control.plugin import Controller, load_controller
from flap_control.stack import ControlStack

HOVER_S = 4.0
MAX_DEVIATION_M = 0.2        # measured 0.088-0.089 m (seeds 1, 2) over 4 s of hover


def test_example_pd_controller_hovers_in_the_embedded_runner():
    from flap_sim.scenario import load_scenario
    from flap_sim.simulator import Simulator
    from flap_tools.runner import run_scenario

    sc = load_scenario('hover', duration_s=HOVER_S, seed=1)
    sim = Simulator(scenario=sc)
    stack = ControlStack.from_config(task='hover', robot=str(sim.robot.source),
                                     overrides=read_yaml(config_path('plugins/pd_attitude.yaml')))
    assert isinstance(stack.attitude.controller, PdAttitude)
    positions, torques = [], []

    class Recorder:
        def on_imu(self, t, m):
            return stack.on_imu(t, m)

        def on_pose(self, t, m):
            return stack.on_pose(t, m)

        def on_tick(self, t):
            out = stack.on_tick(t)
            if out:
                positions.append(sim.true_state().position_m.copy())
            torques.extend((m.vector.x, m.vector.y, m.vector.z) for topic, m in out if topic == C.TORQUE_COMMAND.name)
            return out

    res = run_scenario(sc, simulator=sim, controller=Recorder(), out_dir=None, log=lambda s: None)
    assert res.end_reason == 'duration' and res.sim_time_s == pytest.approx(HOVER_S)
    p = np.array(positions)
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(torques))
    assert np.any(np.abs(torques) > 0.0)                     # the plugin's torque reached the robot
    assert np.linalg.norm(p - p[0], axis=1).max() < MAX_DEVIATION_M
    assert stack.health_events['attitude_node'] <= 2          # the start-up warning and its recovery


def test_plugin_by_name_and_refusals():
    pd = load_controller('flap_control.examples.pd_attitude.PdAttitude',
                         {'k_R': 1.0, 'k_Omega': 0.1, 'torque_limit_n_m': 0.5})
    assert isinstance(pd, Controller)
    with pytest.raises(ValueError, match='cannot load'):
        load_controller('flap_control.examples.pd_attitude:NoSuchController')
    with pytest.raises(ValueError, match='not a flap_control.plugin.Controller'):
        load_controller('collections:OrderedDict')
    with pytest.raises(ValueError, match='cannot load'):
        ControlStack.from_config(task='hover', attitude_plugin='no_such_package.mod:Ctl')


def test_a_plugin_returning_nan_is_reset_and_neutral():
    from flap_control.params import attitude_params, load_node_params
    from flap_control.records import ImuSample, PoseSample, Setpoint
    from flap_control.units import AttitudeUnit

    class Broken:
        resets = 0

        def on_imu(self, s):
            pass

        def on_pose(self, s):
            pass

        def on_tick(self, t_s, dt_s, sp):
            return (math.nan, 0.0, 0.0)

        def reset(self):
            self.resets += 1

    ctl = Broken()
    unit = AttitudeUnit(attitude_params(load_node_params('attitude_node')), controller=ctl)
    z3 = (0.0, 0.0, 0.0)
    unit.on_pose(PoseSample(0, C.FRAME_WORLD, z3, (0.0, 0.0, 0.0, 1.0)))
    unit.on_rates(ImuSample(10_000_000, C.FRAME_IMU, (0.0, 0.0, 0.0, 1.0), z3, z3))
    out = unit.on_setpoint(Setpoint.build(10_000_000, z3, np.eye(3), z3, z3, z3, z3, 0))
    cmd = [r for topic, r in out if topic == C.ACTUATOR_COMMAND.name]
    assert ctl.resets == 1 and len(cmd) == 1 and set(cmd[0].values.values()) == {0.0}
    assert 'non-finite torque' in unit.health.last_message
