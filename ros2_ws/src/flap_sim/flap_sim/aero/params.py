"""Aerodynamic parameters (config/aero.yaml, docs/model.md sections 2-3), read through a declared schema."""
from __future__ import annotations

import os
from dataclasses import dataclass, replace

from flap_msgs_py.config import Field, config_path, load_config

STRIP_VELOCITY_MODES = ('strip_point', 'wing_com_plus_offset')
COEFFICIENT_MODELS = ('lee2016', 'dickinson1999')
COP_MIRROR_MODES = ('chord', 'angle')

AERO_SCHEMA = {
    'rho': Field(float, unit='kg/m^3', range=(0.0, 100.0), doc='air density'),
    'Re': Field(float, range=(1.0, 1e8), doc='mean Reynolds number (Lee 2016 coefficients)'),
    'coefficient_model': Field(str, choices=COEFFICIENT_MODELS),
    'x0_hat': Field(float, unit='1', range=(0.0, 1.0), doc='pitch-axis chordwise position / chord'),
    'cop_translational_mirror': Field(str, choices=COP_MIRROR_MODES, default='chord'),
    'cop_rotational': Field(float, unit='1', range=(0.0, 1.0)),
    'cop_added_mass': Field(float, unit='1', range=(0.0, 1.0)),
    'strip_velocity': Field(str, choices=STRIP_VELOCITY_MODES),
    'min_speed': Field(float, unit='m/s', range=(0.0, 1.0), default=1e-9),
    'induced_flow': {
        'S_d': Field(float, unit='m^2', range=(1e-9, 100.0), doc='actuator-disk area'),
        'wing_to_tail_distance': Field(float, unit='m', range=(0.0, 100.0)),
        'history_capacity': Field(float, unit='s', range=(0.0, 3600.0)),
    },
}


@dataclass(frozen=True)
class AeroParams:
    """Validated contents of config/aero.yaml (SI units).

    rho_kg_m3: air density; re: Reynolds number; coefficient_model: 'lee2016' | 'dickinson1999';
    x0_hat: pitch-axis chordwise position / chord; cop_*: centre-of-pressure fractions of the chord
    from the leading edge; cop_translational_mirror: 'chord' | 'angle' (see config/aero.yaml);
    strip_velocity: 'strip_point' | 'wing_com_plus_offset'; min_speed_m_s: relative speed below which
    a strip carries no translational or rotational force; S_d_m2: actuator-disk area;
    wing_to_tail_distance_m; history_capacity_s: wake-delay history length.
    """

    rho_kg_m3: float = 1.29
    re: float = 7000.0
    coefficient_model: str = 'lee2016'
    x0_hat: float = 0.0
    cop_translational_mirror: str = 'chord'
    cop_rotational: float = 0.5
    cop_added_mass: float = 0.5625
    strip_velocity: str = 'strip_point'
    min_speed_m_s: float = 1e-9
    S_d_m2: float = 0.0353
    wing_to_tail_distance_m: float = 0.15
    history_capacity_s: float = 1.0

    def with_(self, **changes) -> 'AeroParams':
        """A copy with some fields changed (validated like the config)."""
        out = replace(self, **changes)
        out.check()
        return out

    def check(self) -> None:
        if self.strip_velocity not in STRIP_VELOCITY_MODES:
            raise ValueError(f'strip_velocity={self.strip_velocity!r}: use one of {STRIP_VELOCITY_MODES}')
        if self.coefficient_model not in COEFFICIENT_MODELS:
            raise ValueError(f'coefficient_model={self.coefficient_model!r}: use one of {COEFFICIENT_MODELS}')
        if self.cop_translational_mirror not in COP_MIRROR_MODES:
            raise ValueError(f'cop_translational_mirror={self.cop_translational_mirror!r}: use one of {COP_MIRROR_MODES}')

    def coefficient_model_object(self):
        """The configured coefficient model (Lee2016 at this Re, or Dickinson1999)."""
        from .coefficients import model_from_name
        return model_from_name(self.coefficient_model, re=self.re)


def load_aero_params(path: str | os.PathLike | None = None) -> AeroParams:
    """Read and validate the `aero:` section of config/aero.yaml (or `path`)."""
    cfg = load_config(config_path('aero.yaml') if path is None else path, AERO_SCHEMA, section='aero')
    ind = cfg['induced_flow']
    return AeroParams(
        rho_kg_m3=cfg['rho'], re=cfg['Re'], coefficient_model=cfg['coefficient_model'], x0_hat=cfg['x0_hat'],
        cop_translational_mirror=cfg['cop_translational_mirror'], cop_rotational=cfg['cop_rotational'],
        cop_added_mass=cfg['cop_added_mass'], strip_velocity=cfg['strip_velocity'],
        min_speed_m_s=cfg['min_speed'], S_d_m2=ind['S_d'], wing_to_tail_distance_m=ind['wing_to_tail_distance'],
        history_capacity_s=ind['history_capacity'])
