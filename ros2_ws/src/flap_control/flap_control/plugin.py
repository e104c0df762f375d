"""The plug-in point for user attitude controllers (docs/plugin_controllers.md).

A user controller replaces the attitude law (tau1/tau2/tau3) inside the attitude unit, so it runs
unchanged in the embedded ControlStack (flap run, replay, benchmarks) and in attitude_node over
DDS. The unit keeps everything around the law: it waits for the tick's inputs, publishes neutral
actuators when they are stale or missing, drops non-finite samples, maps the torque to the
actuators (allocation, docs/model.md 4.7) and resets the controller when it returns a non-finite torque.

Select one by dotted name ('package.module:factory' or 'package.module.factory') in
config/control.yaml `attitude_node.plugin` (its keyword arguments in `plugin_params`), with
ControlStack.from_config(attitude_plugin=...) or, for attitude_node,
`-p plugin:=NAME`. The factory is called as factory(**plugin_params).
"""
from __future__ import annotations

import importlib
from typing import Any, Mapping, Protocol, Sequence, runtime_checkable

from .records import ImuSample, PoseSample, Setpoint


@runtime_checkable
class Controller(Protocol):
    """An attitude controller: samples in, body torque out, all SI.

    Frames: world ENU (x east, y north, z up), body FLU (x forward, y left, z up); quaternions
    (x, y, z, w) rotate body to world.

    on_imu(sample)   every finite rate sample the attitude unit receives (/flap/imu/filtered, or
                     /flap/imu with use_rate_filter false): sample.angular_velocity is the body FLU
                     angular velocity in rad/s, sample.t_ns its stamp in ns.
    on_pose(sample)  every finite pose sample (/flap/pose): sample.position in m (world ENU),
                     sample.orientation body -> world; stamped when measured (mocap latency).
    on_tick(t_s, dt_s, setpoint) -> torque
                     once per control tick, after the tick's inputs arrived: t_s the tick time in s,
                     dt_s the time since the previous tick in s (the control period on the first),
                     setpoint.R_d (body -> world), setpoint.Omega_d (rad/s, body) and
                     setpoint.Omega_d_dot (rad/s^2). Returns the body FLU torque (3,) in N m.
    reset()          after a non-finite torque: forget integrators and adaptive state.
    """

    def on_imu(self, sample: ImuSample) -> None: ...

    def on_pose(self, sample: PoseSample) -> None: ...

    def on_tick(self, t_s: float, dt_s: float, setpoint: Setpoint) -> Sequence[float]: ...

    def reset(self) -> None: ...


def load_controller(name: str, params: Mapping[str, Any] | None = None) -> Controller:
    """The controller made by the factory called `name` ('package.module:factory' or
    'package.module.factory') with keyword arguments params; ValueError when it cannot be loaded or
    the object is not a Controller."""
    module, sep, attr = name.partition(':')
    if not sep:
        module, _, attr = name.rpartition('.')
    if not module or not attr:
        raise ValueError(f"attitude plugin {name!r}: give 'package.module:factory'")
    try:
        factory = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f'attitude plugin {name!r}: cannot load it ({exc})') from exc
    obj = factory(**dict(params or {}))
    if not isinstance(obj, Controller):
        missing = [m for m in ('on_imu', 'on_pose', 'on_tick', 'reset') if not callable(getattr(obj, m, None))]
        raise ValueError(f'attitude plugin {name!r}: {type(obj).__name__} is not a flap_control.plugin.Controller '
                         f'(missing {missing})')
    return obj
