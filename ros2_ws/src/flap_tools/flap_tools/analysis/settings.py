"""The analysis settings of config/analysis.yaml, checked against a declared schema (units, ranges)."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from flap_msgs_py.config import Field, config_path, load_config

SCHEMA = {
    'steady_state': {
        'rms_window_s': Field(float, unit='s', range=(1e-3, None)),
        'band_factor': Field(float, range=(1.0, None)),
        'hold_s': Field(float, unit='s', range=(0.0, None)),
        'min_settle_s': Field(float, unit='s', range=(0.0, None)),
        'max_settle_fraction': Field(float, range=(0.0, 0.95)),
        'trim_end_s': Field(float, unit='s', range=(0.0, None)),
    },
    'rates': {'missing_factor': Field(float, range=(1.0, None)),
              'expected': Field(dict, item=Field(str)),
              'events': Field(list, item=Field(str)),
              'several_per_stamp': Field(list, item=Field(str), default=[])},
    'saturation': {'tolerance_fraction': Field(float, range=(0.0, 0.5))},
    'airborne': {
        'min_altitude_m': Field(float, unit='m'),
        'motor_stop_margin_us': Field(float, unit='us', range=(0.0, None)),
        'min_duration_s': Field(float, unit='s', range=(0.0, None)),
        'merge_gap_s': Field(float, unit='s', range=(0.0, None)),
        'fall_trim_s': Field(float, unit='s', range=(0.0, None), default=0.0),
    },
    'import': {'rotation_tolerance': Field(float, range=(0.0, 1.0))},
    'plots': {
        'span_instants_fraction': Field(list, item=Field(float, range=(0.0, 1.0))),
        'dpi': Field(int, range=(30, 600)),
    },
    'render': {
        'width_px': Field(int, range=(32, 4096)),
        'height_px': Field(int, range=(32, 4096)),
        'fps': Field(float, unit='Hz', range=(1.0, 120.0)),
        'duration_max_s': Field(float, unit='s', range=(0.1, None)),
        'snapshots': Field(int, range=(1, 50)),
        'arrow_m_per_n': Field(float, range=(0.0, None), doc='arrow length per newton (m/N)'),
        'arrow_width_m': Field(float, unit='m', range=(0.0, None)),
        'headlight_ambient': Field(float, range=(0.0, 1.0)),
        'headlight_diffuse': Field(float, range=(0.0, 1.0)),
    },
}


@dataclass(frozen=True)
class SteadyState:
    """Automatic steady-state window rule (see config/analysis.yaml for the definition)."""

    rms_window_s: float
    band_factor: float
    hold_s: float
    min_settle_s: float
    max_settle_fraction: float
    trim_end_s: float


@lru_cache(maxsize=8)
def _load(path: str) -> dict:
    return load_config(path, SCHEMA, section='analysis')


def analysis_config(path: str | Path | None = None) -> dict:
    """The checked `analysis` section of config/analysis.yaml (or of `path`)."""
    return _load(str(path or config_path('analysis.yaml')))


def steady_state_settings(path: str | Path | None = None) -> SteadyState:
    """SteadyState rule from the config."""
    return SteadyState(**analysis_config(path)['steady_state'])
