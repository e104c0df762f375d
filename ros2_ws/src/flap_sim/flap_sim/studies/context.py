"""What every study needs: its parameters, the robot's facts and where outputs go."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from flap_msgs_py.mixing import wing_biases

from .core import CaseSpec
from .params import case_timing


@dataclass(frozen=True)
class RobotFacts:
    """The robot facts the studies use (from the simulator's robot description).

    weight_N: total mass times g (N). f_hover_hz: the robot config's hover frequency (None until the
    trim study has written it). band_hz: (low, high) controller band. spring_stiffness: passive-pitch
    spring per wing {wing: N m/rad}. wings: names of the flapping surfaces; tails: surfaces that
    receive induced flow; drives: stroke drives; has_rudder: whether a rudder joint exists.
    """

    name: str
    config_path: str
    mass_kg: float
    weight_N: float
    f_hover_hz: float | None
    band_hz: tuple | None
    spring_stiffness: dict
    wings: tuple
    tails: tuple
    drives: tuple
    has_rudder: bool
    has_induced_flow: bool
    bias_limit_rad: float = math.pi / 4
    has_bias: bool = True
    rudder_range_rad: tuple | None = None


@dataclass
class StudyContext:
    name: str
    params: dict
    robot: RobotFacts
    strip_velocity: str
    out_dir: Path
    jobs: int | None
    progress: bool = True
    notes: list = field(default_factory=list)

    def spec(self, index: int, label: str, freq_hz: float, **kw) -> CaseSpec:
        """A CaseSpec for this study and robot at freq_hz with the study's settle/average timing."""
        timing = case_timing(self.params, freq_hz, kw.pop('settle_cycles', None), kw.pop('average_cycles', None))
        return CaseSpec(study=self.name, index=index, label=label, robot=self.robot.config_path,
                        strip_velocity=self.strip_velocity, freq_hz=float(freq_hz),
                        settle_s=timing.settle_s, average_s=timing.average_s, record_s=timing.record_s,
                        wake_history_s=self.params['wake_history_s'],
                        wake_settle_cycles=self.params['wake_settle_cycles'], **kw)


def bias_from_commands(pitch_cmd_rad: float, yaw_cmd_rad: float, limit_rad: float = math.pi / 4) -> tuple[float, float]:
    """docs/model.md 4.7: left bias = pitch - yaw, right bias = pitch + yaw, each limited to +-limit_rad.

    The one implementation of the table: flap_msgs_py.mixing.wing_biases.
    """
    left, right = wing_biases(float(pitch_cmd_rad), float(yaw_cmd_rad), float(limit_rad))
    return float(left), float(right)
