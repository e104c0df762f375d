"""Quasi-steady blade-element aerodynamics (docs/model.md sections 2 and 3), free of ROS and MuJoCo.

    from flap_sim.aero import AeroSystem, SurfaceKinematics, load_authors_surface
    wing = load_authors_surface('wing')                 # 40 strips, surface frame: span x, chord -y
    system = AeroSystem([wing, wing, wing, wing])       # params from config/aero.yaml
    res = system.evaluate(SurfaceKinematics(origin, R, v, omega, acc, omega_dot))   # (B, S, ...) arrays
    res.force_total, res.moment_about(com), res.hinge_moment, res.lift, res.alpha  ...

See README.md in this folder for the exact signatures, frames and units.
"""
from .blade_element import reference_evaluate
from .coefficients import CoefficientModel, Dickinson1999, Lee2016, model_from_name, rotational_coefficient
from .induced import InducedFlow, WakeDelay
from .params import AERO_SCHEMA, AeroParams, load_aero_params
from .strips import StripGeometry, authors_tables, load_authors_surface, load_strip_table
from .system import AeroResult, AeroSystem, BladeElementModel, SurfaceKinematics

__all__ = ['AERO_SCHEMA', 'AeroParams', 'AeroResult', 'AeroSystem', 'BladeElementModel', 'CoefficientModel',
           'Dickinson1999', 'InducedFlow', 'Lee2016', 'StripGeometry', 'SurfaceKinematics', 'WakeDelay',
           'authors_tables', 'load_aero_params', 'load_authors_surface', 'load_strip_table', 'model_from_name',
           'reference_evaluate', 'rotational_coefficient']
