"""A real flight replayed in closed loop: the controllers fly the fitted simulator from the log's start.

The scenario starts at the logged state at the beginning of the longest airborne segment (pose,
velocity, body rate) and flies the task `hover` (hold that point, identity attitude as the authors'
attitude-hold flights) with the log's attitude controller (file name tau1..3) and u_t1, for that
segment's length. Between the controllers and the simulator the commands go the real chain's way:
through the nominal channel map to PWM (its band and pulse limits: the saturation the real robot
had) and back through the fitted map (bridge.yaml beside the robot), so the simulator gets what
the fitted model says the real actuators did. No sensor noise; ground contact ends the run.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from flap_msgs_py import contract as C
from flap_msgs_py.conversions import joint_state_to_dict, make_joint_state, stamp_to_ns


class ChannelChain:
    """Wraps a controller: its actuator commands -> nominal PWM -> fitted values; records the poses."""

    def __init__(self, controller, nominal, fitted):
        self.controller, self.nominal, self.fitted = controller, nominal, fitted
        self.t, self.R, self.saturated = [], [], 0

    def describe(self) -> str:
        return self.controller.describe() + ' through the fitted PWM maps'

    def _map(self, items: list) -> list:
        out = []
        for topic, msg in items:
            if topic == C.ACTUATOR_COMMAND.name:
                values = joint_state_to_dict(msg)
                us = self.nominal.to_us(values)
                self.saturated += sum(1 for s in self.nominal.specs.values() if us[s.channel] in (s.min_us, s.max_us))
                mapped = {j: v for j, v in self.fitted.from_us(us).items() if j in values}
                msg = make_joint_state(stamp_to_ns(msg.header.stamp), mapped)
            out.append((topic, msg))
        return out

    def on_imu(self, t_ns, msg):
        return self._map(self.controller.on_imu(t_ns, msg))

    def on_pose(self, t_ns, msg):
        q = msg.pose.orientation
        self.t.append(t_ns * 1e-9)
        self.R.append(Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix())
        return self._map(self.controller.on_pose(t_ns, msg))

    def on_tick(self, t_ns):
        return self._map(self.controller.on_tick(t_ns))


def replay_closed_loop(robot_path, fd, out_dir: Path, strip_velocity: str = '', max_duration_s: float = 10.0,
                       log=print) -> dict:
    """Fly the replay (module docstring); plot its roll/pitch/yaw beside the log's; return the figures."""
    from flap_bridge.channel_map import ChannelMap
    from flap_sim.simulator import Simulator
    from flap_tools.flight_import import channel_map, controller_of
    from flap_tools.runner import make_controller, run_scenario
    from flap_sim.scenario import load_scenario
    a, b = max(fd.segments, key=lambda s: s[1] - s[0])
    dur = min(b - a, max_duration_s)
    p, R, v, w = fd.state_at(a)
    rpy = Rotation.from_matrix(R).as_euler('ZYX')[::-1]
    ctrl = controller_of(fd.source) or 'tau3'
    sc = load_scenario({'name': 'closed_loop_replay', 'robot': str(robot_path), 'duration': dur, 'seed': 1,
                        'ground': {'enabled': True, 'end_on_contact': True}, 'sensor_noise': False,
                        'start': {'position': [float(x) for x in p], 'rpy': [float(x) for x in rpy],
                                  'velocity': [float(x) for x in v], 'angular_velocity': [float(x) for x in w]},
                        'task': 'hover', 'attitude_controller': ctrl, 'trajectory_controller': 'u_t1',
                        'strip_velocity': strip_velocity})
    sim = Simulator(scenario=sc)
    fitted = ChannelMap.from_config(Path(robot_path).parent / 'bridge.yaml')
    chain = ChannelChain(make_controller(sc, sim.robot.source), channel_map(), fitted)
    log(f'closed-loop replay of {Path(fd.source).name} [{a:.2f}, {a + dur:.2f}] s with {ctrl} + u_t1 ...')
    res = run_scenario(sc, simulator=sim, controller=chain, log=lambda s: None)
    t_sim = np.array(chain.t)
    eul_sim = Rotation.from_matrix(np.array(chain.R)).as_euler('ZYX')[:, ::-1] if chain.R else np.zeros((0, 3))
    k = (fd.t >= a) & (fd.t <= a + dur)
    eul_real = Rotation.from_matrix(fd.R[k]).as_euler('ZYX')[:, ::-1]
    t_real = fd.t[k] - a
    _plot(out_dir / 'closed_loop_attitude.png', t_real, eul_real, t_sim, eul_sim, f'{Path(fd.source).stem}: '
          f'{ctrl} + u_t1 in the fitted simulator vs the real flight')
    rms = lambda e: [float(np.sqrt(np.mean(np.unwrap(e[:, i]) ** 2))) if len(e) else float('nan') for i in range(3)]
    return {'flight': str(fd.source), 'segment_s': [a, a + dur], 'controller': f'{ctrl} + u_t1',
            'end_reason': res.end_reason, 'end_detail': res.end_detail, 'sim_time_s': res.sim_time_s,
            'rpy_rms_real_rad': rms(eul_real), 'rpy_rms_sim_rad': rms(eul_sim),
            'saturated_channel_samples': chain.saturated, 'plot': 'closed_loop_attitude.png'}


def _plot(path, t_real, e_real, t_sim, e_sim, title) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    for i, (ax, name) in enumerate(zip(axes, ('roll', 'pitch', 'yaw'))):
        ax.plot(t_real, np.degrees(e_real[:, i]), 'k-', lw=1, label='real (mocap)')
        if len(t_sim):
            ax.plot(t_sim, np.degrees(e_sim[:, i]), 'C0-', lw=1, label='fitted simulator, closed loop')
        ax.set_ylabel(f'{name} (deg)')
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel('time from the segment start (s)')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
