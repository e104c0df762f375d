"""Study parameters: the schema of config/studies.yaml and its loader.

Every number a study uses (frequencies, cases, cycles to settle and to average, the free-flow speed)
lives in config/studies.yaml under `studies:`; this schema states each key's type, unit and range.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flap_msgs_py.config import Field, config_path, load_config

STRIP_VELOCITY_CHOICES = ('strip_point', 'wing_com_plus_offset')
FREE_FLOW_DIRECTIONS = {'+X': (1.0, 0.0, 0.0), '-X': (-1.0, 0.0, 0.0), '+Y': (0.0, 1.0, 0.0), '-Y': (0.0, -1.0, 0.0)}

_FREQ = Field(float, unit='Hz', range=(0.5, 200.0))
_STEP = Field(float, unit='Hz', range=(0.05, 50.0))
_ANGLE = Field(float, unit='rad', range=(-math.pi, math.pi))
_WIND = Field(list, item=Field(float, unit='m/s', range=(-50.0, 50.0)), length=3, doc='free flow in world (m/s)')

SCHEMA = {
    'robot': Field(str, doc='robot name (config/robots/<name>.yaml) or a path'),
    'strip_velocity': Field(str, choices=STRIP_VELOCITY_CHOICES, default='strip_point'),
    'settle_cycles': Field(int, unit='1', range=(0, 1000), doc='whole cycles discarded before averaging'),
    'settle_min_s': Field(float, unit='s', range=(0.0, 60.0), doc='settle at least this long'),
    'average_cycles': Field(int, unit='1', range=(1, 1000), doc='whole cycles averaged'),
    'record_cycles': Field(int, unit='1', range=(0, 1000), doc='last cycles of each case written to the MCAP'),
    'wake_history_s': Field(float, unit='s', range=(0.0, 60.0),
                            doc="each case's wake-delay history (longer of this and config/aero.yaml's)"),
    'wake_settle_cycles': Field(int, unit='1', range=(0, 1000),
                                doc='whole cycles the wake must have reached the tails before averaging'),
    'sweep_min_hz': _FREQ,
    'sweep_max_hz': _FREQ,
    'passive_rotation': {
        'spring_stiffness': Field(float, unit='N m/rad', range=(0.0, 10.0)),
        'cases': Field(list, item={'freq_hz': _FREQ, 'wind_mps': _WIND,
                                   'paper_pitch_max': Field(float, unit='rad', range=(-math.pi, math.pi), default=None),
                                   'paper_pitch_min': Field(float, unit='rad', range=(-math.pi, math.pi), default=None)}),
        'at_hover': Field(bool, default=True),
        'cycles_shown': Field(int, unit='1', range=(1, 100)),
    },
    'wing_forces': {
        'cases': Field(list, item={'freq_hz': _FREQ, 'wind_mps': _WIND,
                                   'paper_added_mass_peak': Field(float, unit='N', range=(0.0, 100.0), default=None)}),
        'paper_stopper_fraction_min': Field(float, unit='1', range=(0.0, 1.0)),
        'cycles_shown': Field(int, unit='1', range=(1, 100)),
    },
    'induced_delay': {'freq_step_hz': _STEP,
                      'paper_delay_exponent': Field(float, unit='1', range=(0.0, 10.0),
                                                    doc="the paper's T_d ~ f^-n, printed beside ours")},
    'averaged_wrench': {
        'freq_step_hz': _STEP,
        'pitch_commands': Field(list, item=_ANGLE),
        'yaw_commands': Field(list, item=_ANGLE),
    },
    'rudder_wrench': {
        'freq_step_hz': _STEP,
        'roll_commands': Field(list, item=_ANGLE),
    },
    'free_flow': {
        'freq_step_hz': _STEP,
        'speed': Field(float, unit='m/s', range=(0.0, 50.0)),
        'directions': Field(list, item=Field(str, choices=tuple(FREE_FLOW_DIRECTIONS))),
    },
    'substeps': {
        'linearisation': {
            'freqs_hz': Field(list, item=_FREQ),
            'settle_s': Field(float, unit='s', range=(0.0, 60.0)),
            'step_ms': Field(float, unit='1', range=(1e-3, 100.0), doc='h of D h / I, ms'),
            'joint': Field(str, doc='passive pitch joint'),
            'surface': Field(str, doc='its surface'),
            'eps_rate': Field(float, unit='1', range=(1e-9, 10.0), doc='rad/s of the rate difference'),
            'eps_acc': Field(float, unit='1', range=(1e-9, 1e4), doc='rad/s^2 of the acceleration difference'),
        },
        'convergence': {
            'counts': Field(list, item=Field(int, unit='1', range=(1, 100))),
            'settle_s': Field(float, unit='s', range=(0.0, 60.0)),
            'cycles': Field(int, unit='1', range=(1, 1000)),
            'free_cycles': Field(list, item=Field(int, unit='1', range=(0, 1000)), length=2),
            'no_aero_rho': Field(float, unit='kg/m^3', range=(0.0, 10.0)),
            'soft_stop_timeconst_s': Field(float, unit='s', range=(1e-4, 1.0)),
        },
    },
    'trim': {
        'freq_min_hz': _FREQ,
        'freq_max_hz': _FREQ,
        'freq_step_hz': _STEP,
        'search_max_hz': Field(float, unit='Hz', range=(0.5, 1000.0),
                               doc='extend the grid (same step) up to here until thrust reaches the weight'),
        'band_below_hz': Field(float, unit='Hz', range=(0.0, 100.0)),
        'band_above_hz': Field(float, unit='Hz', range=(0.0, 100.0)),
    },
}

DEFAULT_FILE = 'studies.yaml'


def load_study_params(path: str | Path | None = None) -> dict:
    """config/studies.yaml (or `path`) validated against SCHEMA; returns the `studies:` mapping."""
    return load_config(config_path(str(path) if path else DEFAULT_FILE), SCHEMA, section='studies')


def frequency_grid(low_hz: float, high_hz: float, step_hz: float) -> np.ndarray:
    """low, low+step, ... up to and including high (within 1e-9 Hz), in Hz."""
    if high_hz < low_hz:
        raise ValueError(f'frequency grid: high {high_hz} Hz is below low {low_hz} Hz')
    n = int(math.floor((high_hz - low_hz) / step_hz + 1e-9)) + 1
    return low_hz + step_hz * np.arange(n)


def sweep_frequencies(params: dict, step_hz: float, f_hover_hz: float | None, band_above_hz: float) -> np.ndarray:
    """A sweep covering the paper's sweep_min..sweep_max Hz and the robot's band up to f_hover + band_above.

    The grid starts at sweep_min_hz with step_hz; its top is max(sweep_max_hz, f_hover + band_above),
    rounded up to the grid.
    """
    top = params['sweep_max_hz']
    if f_hover_hz is not None:
        top = max(top, f_hover_hz + band_above_hz)
    low = params['sweep_min_hz']
    n = int(math.ceil((top - low) / step_hz - 1e-9)) + 1
    return low + step_hz * np.arange(n)


@dataclass(frozen=True)
class Timing:
    """How long a case runs: settle_s discarded, then average_cycles whole cycles at freq_hz."""

    freq_hz: float
    settle_s: float
    average_s: float
    record_s: float

    @property
    def duration_s(self) -> float:
        return self.settle_s + self.average_s


def case_timing(params: dict, freq_hz: float, settle_cycles: int | None = None,
                average_cycles: int | None = None) -> Timing:
    """Settle for max(settle_cycles / f, settle_min_s) rounded up to whole cycles, then average whole cycles."""
    period = 1.0 / freq_hz
    sc = params['settle_cycles'] if settle_cycles is None else settle_cycles
    ac = params['average_cycles'] if average_cycles is None else average_cycles
    settle_n = max(sc, int(math.ceil(params['settle_min_s'] / period - 1e-9)))
    rec = min(params['record_cycles'], ac)
    return Timing(freq_hz, settle_n * period, ac * period, rec * period)
