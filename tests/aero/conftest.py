"""Helpers for the aerodynamics tests: kinematics of a wing stroking about a vertical axis."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flap_sim.aero import AeroParams, SurfaceKinematics


def rot_z(phi):
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def stroke_kinematics(phi, phi_dot, phi_ddot, pitch, pitch_dot=0.0, root_m=0.0):
    """One wing stroking about world z: surface frame (span x, chord -y) turned so that at pitch = 0
    the chord points down (-z world), then pitched by `pitch` about the span axis, then swept by phi
    about z. The surface origin sits root_m out along the span from the stroke axis.
    Returns SurfaceKinematics with (S=1, ...) arrays (unbatched)."""
    R_stroke = rot_z(phi)
    R0 = rot_x(math.pi / 2)             # surface -y (chord) -> world -z
    R = R_stroke @ R0 @ rot_x(pitch)
    origin = R_stroke @ np.array([root_m, 0.0, 0.0])
    omega = np.array([0.0, 0.0, phi_dot]) + R_stroke @ R0 @ np.array([pitch_dot, 0.0, 0.0])
    omega_dot = np.array([0.0, 0.0, phi_ddot])   # (pitch_ddot = 0; cross term of phi_dot and pitch_dot)
    omega_dot = omega_dot + np.cross([0.0, 0.0, phi_dot], R_stroke @ R0 @ np.array([pitch_dot, 0.0, 0.0]))
    v = np.cross([0.0, 0.0, phi_dot], origin)
    acc = np.cross([0.0, 0.0, phi_ddot], origin) + np.cross([0.0, 0.0, phi_dot], v)
    return SurfaceKinematics(origin[None], R[None], v[None], omega[None], acc[None], omega_dot[None])


def stack(kins):
    """Stack unbatched single-surface kinematics into a batch (B, 1, ...)."""
    return SurfaceKinematics(*[np.stack([getattr(k, f) for k in kins]) if getattr(kins[0], f) is not None else None
                               for f in SurfaceKinematics._fields])


@pytest.fixture
def params():
    """Parameters as in config/aero.yaml, read through the schema."""
    from flap_sim.aero import load_aero_params
    return load_aero_params()


@pytest.fixture
def plain_params():
    return AeroParams()
