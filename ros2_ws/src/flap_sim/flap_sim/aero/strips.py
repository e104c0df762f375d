"""Strip (blade-element) geometry of one lifting surface, in the surface's own frame.

Surface frame convention (the authors' strip tables and `flap geometry`): the leading edge lies on
the surface x axis (span axis), the chord runs from the leading edge towards y < 0 (chord axis -y),
so the wing normal span x chord is -z. The frame's origin is the point the simulator gives the
kinematics of (on the pitch hinge / leading edge).

Strip width (docs/model.md section 2): the N strips tile the span exactly, width span/N each, with the
chord taken at each strip's centre. A shipped table lists N points that include both ends of the
span; `load_strip_table` resamples it linearly at the N strip centres (the authors gave each of the
N points a full width span/(N-1), overcounting the area by about 2 %).
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flap_msgs_py.config import config_path

SPAN_AXIS = (1.0, 0.0, 0.0)
CHORD_AXIS = (0.0, -1.0, 0.0)


@dataclass(frozen=True, eq=False)
class StripGeometry:
    """One surface's strips, surface frame, SI units.

    leading_edge_m: (N, 3) leading-edge point of each strip (where its velocity is taken and its
    centres of pressure start); chord_m: (N,) chord lengths; width_m: (N,) strip widths along the
    span; span_axis, chord_axis: unit vectors (3,) in the surface frame (orthogonal; chord axis
    points from the leading to the trailing edge); name: for messages and plots.
    """

    leading_edge_m: np.ndarray
    chord_m: np.ndarray
    width_m: np.ndarray
    span_axis: np.ndarray = field(default_factory=lambda: np.array(SPAN_AXIS))
    chord_axis: np.ndarray = field(default_factory=lambda: np.array(CHORD_AXIS))
    name: str = 'surface'

    def __post_init__(self):
        le = np.ascontiguousarray(np.asarray(self.leading_edge_m, dtype=float).reshape(-1, 3))
        c = np.ascontiguousarray(np.asarray(self.chord_m, dtype=float).reshape(-1))
        w = np.ascontiguousarray(np.asarray(self.width_m, dtype=float).reshape(-1))
        sa = np.asarray(self.span_axis, dtype=float).reshape(3)
        ca = np.asarray(self.chord_axis, dtype=float).reshape(3)
        n = len(c)
        if n == 0:
            raise ValueError(f'StripGeometry {self.name!r}: no strips. Fix: give at least one strip')
        if le.shape != (n, 3) or w.shape != (n,):
            raise ValueError(f'StripGeometry {self.name!r}: leading_edge_m {le.shape}, chord_m {c.shape} and '
                             f'width_m {w.shape} disagree. Fix: give N points (N, 3), N chords, N widths')
        if not (np.all(np.isfinite(le)) and np.all(np.isfinite(c)) and np.all(np.isfinite(w))):
            raise ValueError(f'StripGeometry {self.name!r}: non-finite values. Fix: check the strip table')
        if np.any(c < 0) or np.any(w <= 0):
            raise ValueError(f'StripGeometry {self.name!r}: chords must be >= 0 and widths > 0 (m). '
                             'Fix: give chords as lengths (|y| of the trailing edge)')
        if abs(np.linalg.norm(sa) - 1) > 1e-9 or abs(np.linalg.norm(ca) - 1) > 1e-9 or abs(sa @ ca) > 1e-9:
            raise ValueError(f'StripGeometry {self.name!r}: span_axis and chord_axis must be orthogonal unit '
                             f'vectors, got {sa} and {ca}. Fix: normalise them')
        for k, v in (('leading_edge_m', le), ('chord_m', c), ('width_m', w), ('span_axis', sa), ('chord_axis', ca)):
            v.setflags(write=False)
            object.__setattr__(self, k, v)

    @property
    def n_strips(self) -> int:
        return len(self.chord_m)

    @property
    def normal_axis(self) -> np.ndarray:
        """Unit wing normal span_axis x chord_axis (surface frame; -z for the default axes)."""
        return np.cross(self.span_axis, self.chord_axis)

    @property
    def area_m2(self) -> float:
        return float(np.sum(self.chord_m * self.width_m))

    @property
    def span_m(self) -> float:
        return float(np.sum(self.width_m))

    @classmethod
    def from_centres(cls, x_m, chord_m, width_m=None, name='surface', span_axis=SPAN_AXIS,
                     chord_axis=CHORD_AXIS) -> 'StripGeometry':
        """Strips at leading-edge positions x_m (along span_axis) with chords; widths default to the
        uniform spacing of x_m (strip centres of a uniform tiling)."""
        x = np.asarray(x_m, dtype=float).reshape(-1)
        if width_m is None:
            if len(x) < 2:
                raise ValueError(f'{name}: one strip needs an explicit width_m')
            width_m = np.full(len(x), (x[-1] - x[0]) / (len(x) - 1))
        le = np.outer(x, np.asarray(span_axis, dtype=float))
        return cls(le, np.asarray(chord_m, dtype=float), np.broadcast_to(width_m, x.shape), np.array(span_axis, float),
                   np.array(chord_axis, float), name)

    @classmethod
    def from_points(cls, x_m, y_m, n_strips: int | None = None, name='surface', span_axis=SPAN_AXIS,
                    chord_axis=CHORD_AXIS) -> 'StripGeometry':
        """From a table of N points including both span ends (x along the span, y the signed trailing
        edge, chord = |y|): n_strips (default N) strips of width span/n_strips, chords linearly
        interpolated at the strip centres."""
        x = np.asarray(x_m, dtype=float).reshape(-1)
        y = np.asarray(y_m, dtype=float).reshape(-1)
        if x.shape != y.shape or len(x) < 2:
            raise ValueError(f'{name}: strip table needs >= 2 points with as many x as y values, got {x.shape}, {y.shape}')
        if np.any(np.diff(x) <= 0):
            raise ValueError(f'{name}: strip-table x must increase strictly along the span. Fix: sort the table')
        n = len(x) if n_strips is None else int(n_strips)
        if n < 1:
            raise ValueError(f'{name}: n_strips must be >= 1, got {n}')
        width = (x[-1] - x[0]) / n
        centres = x[0] + (np.arange(n) + 0.5) * width
        chords = np.interp(centres, x, np.abs(y))
        return cls.from_centres(centres, chords, np.full(n, width), name, span_axis, chord_axis)


def load_strip_table(x_path: str | os.PathLike, y_path: str | os.PathLike | None = None,
                     n_strips: int | None = None, name: str | None = None, **axes) -> StripGeometry:
    """Read a strip table and make N strips of width span/N (chords resampled at the strip centres).

    Forms: two NPY files (x_path = ..._X_pos.npy of N leading-edge positions including both ends,
    y_path = ..._Y_pos.npy of signed trailing-edge y, m); or one CSV with columns `x_m,chord_m`
    written by `flap geometry` (strip centres and chords; widths = their uniform spacing; n_strips
    must then be None). Relative paths are looked up under config/ (e.g. 'geometry/...npy').
    `axes`: span_axis, chord_axis (surface frame) if not the default x / -y.
    """
    xp = Path(config_path(str(x_path)))
    label = name or xp.stem
    if xp.suffix.lower() == '.csv':
        if y_path is not None or n_strips is not None:
            raise ValueError(f'{xp}: a CSV strip table holds strip centres; do not pass y_path or n_strips')
        with xp.open() as fh:
            header = fh.readline().strip().split(',')
        if header[:2] != ['x_m', 'chord_m']:
            raise ValueError(f'{xp}: expected CSV columns x_m,chord_m, got {header}. Fix: write it with flap geometry')
        data = np.loadtxt(xp, delimiter=',', skiprows=1, ndmin=2)
        return StripGeometry.from_centres(data[:, 0], data[:, 1], name=label, **axes)
    if y_path is None:
        raise ValueError(f'{xp}: an NPY strip table needs the Y file too (y_path)')
    yp = Path(config_path(str(y_path)))
    for p in (xp, yp):
        if not p.is_file():
            raise FileNotFoundError(f'strip table {p} not found. Fix: give a path relative to config/ or absolute')
    return StripGeometry.from_points(np.load(xp), np.load(yp), n_strips, name=label, **axes)


def authors_tables() -> dict[str, tuple[str, str]]:
    """The shipped strip tables (config/geometry/): name -> (X file, Y file) relative to config/."""
    g = 'geometry/SimpleFlapper0'
    return {
        'wing': (f'{g}Wing40BLE_X_pos.npy', f'{g}Wing40BLE_Y_pos.npy'),
        'tail_vertical': (f'{g}Tail_V20BLE_X_pos.npy', f'{g}Tail_V20BLE_Y_pos.npy'),
        'tail_horizontal': (f'{g}Tail_H20BLE_X_pos.npy', f'{g}Tail_H20BLE_Y_pos.npy'),
    }


def load_authors_surface(which: str, n_strips: int | None = None) -> StripGeometry:
    """'wing' (40 strips), 'tail_vertical' or 'tail_horizontal' (20 strips) from config/geometry/."""
    tables = authors_tables()
    if which not in tables:
        raise ValueError(f'unknown authors surface {which!r}: use one of {list(tables)}')
    x, y = tables[which]
    return load_strip_table(x, y, n_strips=n_strips, name=which)
