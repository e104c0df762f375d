"""The settings of config/identify.yaml (sim-to-real and `flap identify attitude`), checked against their schema."""
from __future__ import annotations

from flap_msgs_py.config import Field, config_path, load_config

SCHEMA = {
    'data': {
        'max_gap_s': Field(float, unit='s', range=(1e-3, None)),
        'rate_smoothing_samples': Field(int, range=(1, 101)),
    },
    'predict': {
        'horizons': Field(list, item=Field(float, range=(1e-3, 10.0))),
        'horizon': Field(float, unit='s', range=(1e-3, 10.0)),
        'window_spacing': Field(float, unit='s', range=(1e-3, None)),
        'warmup': Field(float, unit='s', range=(0.0, 10.0)),
    },
    'fit': {
        'thrust_frequencies': Field(list, item=Field(float, range=(0.1, 3.0))),
        'moment_step': Field(float, range=(1e-3, 1.0), doc='rad'),
        'sensitivity_cycles': Field(int, range=(1, 50)),
        'delays': Field(list, item=Field(float, range=(0.0, 1.0))),
        'accel_smoothing_samples': Field(int, range=(1, 101)),
        'bootstrap': Field(int, range=(0, 10000)),
        'block': Field(float, unit='s', range=(0.01, None)),
        'min_gain': Field(float, range=(1e-4, 10.0)),
        'fit_fraction': Field(float, range=(0.01, 1.0)),
    },
    'attitude': {                       # `flap identify attitude` (identify/attitude.py)
        'duration_s': Field(float, unit='s', range=(1.0, 600.0)),
        'settle_s': Field(float, unit='s', range=(0.0, 60.0)),
        'f_min_hz': Field(float, unit='Hz', range=(1e-3, None)),
        'f_max_hz': Field(float, unit='Hz', range=(1e-3, None)),
        'n_frequencies': Field(int, range=(3, 300)),
        'amplitude_rad': Field(float, unit='rad', range=(0.0, 0.5)),
        'seed': Field(int, range=(0, None)),
    },
}


def identify_config(path=None) -> dict:
    """config/identify.yaml (or path), validated."""
    return load_config(config_path(path or 'identify.yaml'), SCHEMA, section='identify')
