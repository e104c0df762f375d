"""EsoUnit: /flap/pose (+ /flap/control/thrust) -> /flap/odom, /flap/eso/disturbance (docs/model.md 4.4)."""
from __future__ import annotations

from flap_msgs_py import contract as C

from ..eso import ExtendedStateObserver
from ..params import EsoParams
from ..records import OdometrySample, PoseSample, StampedVector, finite
from ..robot_params import RobotParams
from .base import WARN, PeriodGate, Unit


class EsoUnit(Unit):
    """The extended state observer on the pose stream, driven by the thrust command.

    The thrust command u_t acts on the robot from its stamp on, so the interval between two poses
    (s_prev, s] is integrated with the newest command stamped at or before s_prev, whatever order
    the messages arrived in (over DDS a pose callback may run before a thrust command already
    queued: the result would depend on the executor). Commands are kept by stamp (the last few).
    Inputs are finite and bounded (the edge, flap_control.limits); should the observer's state still
    go non-finite, it is reset (the next pose starts it again), nothing is published and the reset
    is reported.
    """

    node_name = 'eso_node'
    KEPT_COMMANDS = 16          # thrust commands kept by stamp (a few control periods)

    def __init__(self, p: EsoParams, robot: RobotParams):
        super().__init__()
        self.eso = ExtendedStateObserver(p.G_p, p.G_v, p.G_z, p.rho_e, robot.mass_kg, robot.g_m_s2,
                                         p.max_gap_s, p.max_dt_s, p.step_s)
        self.gate = PeriodGate(p.publish_period_s)
        self.timeout_ns = int(p.input_timeout_s * 1e9)
        self.hover = (0.0, 0.0, robot.g_m_s2)
        self.commands: list = []           # (stamp_ns, (ux, uy, uz)), sorted by stamp
        self.resets = 0                    # times the observer's state went non-finite and was reset

    def inputs(self):
        return {C.POSE.name: self.on_pose, C.THRUST_COMMAND.name: self.on_thrust}

    def outputs(self):
        return [C.ODOM.name, C.ESO_DISTURBANCE.name, C.CONTROL_STATUS.name]

    def on_thrust(self, u: StampedVector) -> list:
        t = u.t_ns
        self.commands.append((t, u.vector))
        if len(self.commands) > 1 and self.commands[-2][0] > t:
            self.commands.sort(key=lambda c: c[0])
        del self.commands[:-self.KEPT_COMMANDS]
        return []

    def _input_at(self, t_ns: int):
        """The command in effect at t_ns: the newest stamped at or before it (None: none yet)."""
        for stamp, u in reversed(self.commands):
            if stamp <= t_ns:
                return stamp, u
        return None

    def on_pose(self, s: PoseSample) -> list:
        t = s.t_ns
        start = self.eso.time_ns if self.eso.initialised else t
        cmd = self._input_at(start)
        if cmd is None or start - cmd[0] > self.timeout_ns:
            self.eso.set_input(self.hover)      # no command in effect (or a stale one): assume hover thrust
        else:
            self.eso.set_input(cmd[1])
        x, y, z = s.position
        po, vo, dist = self.eso.update(t, x, y, z)
        if not finite(*po, *vo, *dist):
            self.eso.reset()
            self.resets += 1
            return self.health.report(t, WARN, 'observer state non-finite: observer reset')
        out = self.health.ok(t)
        if self.gate.due(t):
            out.append((C.ODOM.name, OdometrySample(t, tuple(po), tuple(vo), s.orientation)))
            out.append((C.ESO_DISTURBANCE.name, StampedVector(t, C.FRAME_WORLD, tuple(dist))))
        return out
