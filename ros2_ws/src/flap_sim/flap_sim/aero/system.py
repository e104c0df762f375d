"""AeroSystem: several lifting surfaces (any strip counts) of B robots evaluated in one call.

Inputs are the rigid-body kinematics of each surface frame (world frame, SI units); the kernel
computes every strip point's velocity itself. See README.md in this folder for the exact API.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np

from .blade_element import reference_evaluate
from .coefficients import CoefficientModel, rotational_coefficient
from .params import AeroParams, load_aero_params
from .strips import StripGeometry

BACKENDS = ('numba', 'numpy')


class SurfaceKinematics(NamedTuple):
    """Rigid-body kinematics of each surface frame, world frame, shapes (B, S, ...) or (S, ...).

    origin: (.., 3) m, surface-frame origin (on the pitch hinge / leading edge);
    R: (.., 3, 3) world-from-surface rotation; v: (.., 3) m/s velocity of the origin;
    omega: (.., 3) rad/s angular velocity (world); acc: (.., 3) m/s^2 linear acceleration of the origin;
    omega_dot: (.., 3) rad/s^2 angular acceleration (acc and omega_dot feed the added mass and
    alpha_dot; None = zero); com, v_com: (.., 3) m, m/s centre of mass of the surface's body and its
    velocity, used only by strip_velocity='wing_com_plus_offset' (None otherwise).
    """

    origin: np.ndarray
    R: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    acc: np.ndarray | None = None
    omega_dot: np.ndarray | None = None
    com: np.ndarray | None = None
    v_com: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class SystemGeometry:
    """Strips of all surfaces concatenated (M = sum of strip counts) plus per-surface axes."""

    leading_edge: np.ndarray    # (M, 3) surface frame, m
    chord: np.ndarray           # (M,) m
    width: np.ndarray           # (M,) m
    strip_surface: np.ndarray   # (M,) int, surface index of each strip
    start: np.ndarray           # (S + 1,) int, strips of surface s are start[s]:start[s+1]
    span_axis: np.ndarray       # (S, 3) surface frame
    chord_axis: np.ndarray      # (S, 3) surface frame

    @classmethod
    def from_surfaces(cls, surfaces: Sequence[StripGeometry]) -> 'SystemGeometry':
        counts = [g.n_strips for g in surfaces]
        start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        return cls(np.ascontiguousarray(np.concatenate([g.leading_edge_m for g in surfaces])),
                   np.ascontiguousarray(np.concatenate([g.chord_m for g in surfaces])),
                   np.ascontiguousarray(np.concatenate([g.width_m for g in surfaces])),
                   np.repeat(np.arange(len(surfaces)), counts).astype(np.int64), start,
                   np.ascontiguousarray(np.array([g.span_axis for g in surfaces])),
                   np.ascontiguousarray(np.array([g.chord_axis for g in surfaces])))


@dataclass(frozen=True)
class KernelParams:
    rho: float
    c_r: float
    model: CoefficientModel
    harmonic: np.ndarray
    cop_rotational: float
    cop_added_mass: float
    cop_mirror_angle: bool
    authors_velocity: bool
    min_speed: float

    @classmethod
    def from_params(cls, p: AeroParams, model: CoefficientModel | None = None) -> 'KernelParams':
        m = model if model is not None else p.coefficient_model_object()
        harm = np.array(m.harmonic if m.harmonic is not None else np.full(8, np.nan), dtype=float)
        return cls(p.rho_kg_m3, rotational_coefficient(p.x0_hat), m, harm, p.cop_rotational, p.cop_added_mass,
                   p.cop_translational_mirror == 'angle', p.strip_velocity == 'wing_com_plus_offset', p.min_speed_m_s)


class AeroResult:
    """Output of AeroSystem.evaluate. Leading shape (B,) if the input was batched, else none.

    Per strip (.., M, ...), world frame, strips of surface s at AeroSystem.slices[s]:
      point (m, leading-edge point), u_w (m/s, relative flow without spanwise part), alpha (rad),
      alpha_dot (rad/s), lift, drag, rotational, added_mass (N, force vectors), cop_translational,
      cop_rotational, cop_added_mass (m, world points where each acts), force (N, their sum),
      moment (N m, about the surface origin).
    Per surface (.., S, ...): force_total (N), moment_origin (N m about the surface origin),
      moment_point (N m about the `point` given to evaluate, default the origin), hinge_moment
      (N m, moment_origin . span axis), lift_total (N, translational lift: drives the induced flow).
    With per_strip=False only the per-surface arrays are filled (per-strip ones are None).
    """

    PER_STRIP = ('point', 'u_w', 'alpha', 'alpha_dot', 'lift', 'drag', 'rotational', 'added_mass',
                 'cop_translational', 'cop_rotational', 'cop_added_mass', 'force', 'moment')
    PER_SURFACE = ('force_total', 'moment_origin', 'moment_point', 'hinge_moment', 'lift_total')

    def __init__(self, arrays: dict, slices: list[slice], origin: np.ndarray, batched: bool):
        self._slices = slices
        self._origin = origin if batched else origin[0]
        for k in self.PER_STRIP + self.PER_SURFACE:
            a = arrays.get(k)
            setattr(self, k, a if (a is None or batched) else a[0])
        self.batched = batched

    def moment_about(self, point) -> np.ndarray:
        """Total moment of each surface about `point` (world, m; shape (3,), (.., S, 3) or (.., 1, 3)), N m."""
        p = np.asarray(point, dtype=float)
        if p.ndim == 1:
            p = p.reshape((1,) * (self.force_total.ndim - 1) + (3,))
        return self.moment_origin + np.cross(self._origin - p, self.force_total)

    def surface(self, s: int) -> dict:
        """Per-strip arrays of surface s (views)."""
        sl = self._slices[s]
        return {k: getattr(self, k)[..., sl, :] if getattr(self, k).ndim >= 2 and getattr(self, k).shape[-1] == 3
                else getattr(self, k)[..., sl] for k in self.PER_STRIP if getattr(self, k) is not None}

    def translational_lift(self, surfaces: Sequence[int] | None = None) -> np.ndarray:
        """Sum of translational lift over the given surfaces (default all), N, world: (.., 3)."""
        lt = self.lift_total if surfaces is None else self.lift_total[..., list(surfaces), :]
        return lt.sum(axis=-2)


class AeroSystem:
    """Blade-element aerodynamics of several surfaces (e.g. 4 wings of 40 strips + 2 tails of 20).

    surfaces: StripGeometry per surface (order = the S axis of the kinematics); params: AeroParams
    (default: config/aero.yaml); model: a CoefficientModel overriding params.coefficient_model;
    backend: 'numba' (compiled, default) or 'numpy' (the reference).
    """

    def __init__(self, surfaces: Sequence[StripGeometry], params: AeroParams | None = None,
                 model: CoefficientModel | None = None, backend: str = 'numba'):
        if not surfaces:
            raise ValueError('AeroSystem needs at least one surface')
        if backend not in BACKENDS:
            raise ValueError(f'backend={backend!r}: use one of {BACKENDS}')
        self.surfaces = tuple(surfaces)
        self.params = params if params is not None else load_aero_params()
        self.params.check()
        self.geometry = SystemGeometry.from_surfaces(self.surfaces)
        self.kparams = KernelParams.from_params(self.params, model)
        if backend == 'numba' and not np.all(np.isfinite(self.kparams.harmonic)):
            raise ValueError(f'{self.kparams.model!r} has no harmonic form: use backend="numpy"')
        self.backend = backend
        self.n_surfaces = len(self.surfaces)
        self.n_strips = int(self.geometry.start[-1])
        st = self.geometry.start
        self.slices = [slice(int(st[s]), int(st[s + 1])) for s in range(self.n_surfaces)]
        self._zeros: dict = {}
        if backend == 'numba':
            from . import kernel  # compiles or loads the cache on first use
            self._kernel = kernel.blade_elements

    def _zero(self, shape):
        z = self._zeros.get(shape)
        if z is None:
            z = np.zeros(shape)
            z.setflags(write=False)
            self._zeros[shape] = z
        return z

    def _prep(self, a, shape, name, required=True):
        if a is None:
            if required:
                raise ValueError(f'AeroSystem.evaluate: {name} is required (shape {shape})')
            return self._zero(shape)
        a = np.asarray(a, dtype=np.float64)
        if a.shape != shape:
            if a.ndim == len(shape) - 1 and a.shape == shape[1:]:
                a = a[None]
            else:
                raise ValueError(f'AeroSystem.evaluate: {name} has shape {a.shape}, expected {shape} '
                                 f'(B robots x {self.n_surfaces} surfaces)')
        return a if a.flags.c_contiguous else np.ascontiguousarray(a)

    def evaluate(self, kin: SurfaceKinematics, free_flow=None, strip_flow=None, point=None,
                 per_strip: bool = True) -> AeroResult:
        """Forces of all strips. kin: SurfaceKinematics with (B, S, ...) or (S, ...) arrays;
        free_flow: (B, S, 3) or (S, 3) wind at each surface, m/s world (None = still air);
        strip_flow: (B, M, 3) or (M, 3) extra flow per strip (e.g. delayed induced flow), summed with
        free_flow; point: (B, S, 3) or (S, 3) moment reference per surface (default: the origin);
        per_strip=False skips the per-strip outputs (totals only, a little faster)."""
        origin = np.asarray(kin.origin, dtype=np.float64)
        batched = origin.ndim == 3
        B = origin.shape[0] if batched else 1
        S, M = self.n_surfaces, self.n_strips
        s3, s33, m3 = (B, S, 3), (B, S, 3, 3), (B, M, 3)
        authors = self.kparams.authors_velocity
        origin = self._prep(origin, s3, 'origin')
        k = dict(origin=origin, R=self._prep(kin.R, s33, 'R'), v=self._prep(kin.v, s3, 'v'),
                 omega=self._prep(kin.omega, s3, 'omega'), acc=self._prep(kin.acc, s3, 'acc', False),
                 omega_dot=self._prep(kin.omega_dot, s3, 'omega_dot', False),
                 com=self._prep(kin.com, s3, 'com (strip_velocity=wing_com_plus_offset)', authors),
                 v_com=self._prep(kin.v_com, s3, 'v_com (strip_velocity=wing_com_plus_offset)', authors))
        fs = self._prep(free_flow, s3, 'free_flow', False)
        fm = self._prep(strip_flow, m3, 'strip_flow', False)
        pt = origin if point is None else self._prep(point, s3, 'point')
        if self.backend == 'numpy':
            out = reference_evaluate(self.geometry, self.kparams, k, fs, fm, pt)
            if not per_strip:
                out = {n: out[n] for n in AeroResult.PER_SURFACE}
            return AeroResult(out, self.slices, origin, batched)
        e = np.empty
        if per_strip:
            strip = dict(point=e(m3), u_w=e(m3), alpha=e((B, M)), alpha_dot=e((B, M)), lift=e(m3), drag=e(m3),
                         rotational=e(m3), added_mass=e(m3), cop_translational=e(m3), cop_rotational=e(m3),
                         cop_added_mass=e(m3), force=e(m3), moment=e(m3))
            sv = list(strip.values())
        else:
            strip = {}
            d3, d1 = self._scratch(B)
            sv = [d3, d3, d1, d1] + [d3] * 9
        surf = dict(force_total=e(s3), moment_origin=e(s3), moment_point=e(s3), hinge_moment=e((B, S)),
                    lift_total=e(s3))
        g, p = self.geometry, self.kparams
        self._kernel(g.leading_edge, g.chord, g.width, g.start, g.span_axis, g.chord_axis,
                     p.rho, p.c_r, p.harmonic, p.cop_rotational, p.cop_added_mass, p.cop_mirror_angle, authors,
                     p.min_speed, k['origin'], k['R'], k['v'], k['omega'], k['acc'], k['omega_dot'], k['com'],
                     k['v_com'], fs, fm, pt, *sv, *surf.values(), per_strip)
        strip.update(surf)
        return AeroResult(strip, self.slices, origin, batched)

    def _scratch(self, B):
        return np.empty((1, 1, 3)), np.empty((1, 1))

    def force_and_moment(self, kin: SurfaceKinematics, point, free_flow=None, strip_flow=None):
        """Cheap path for applying the wrench once per body: per surface total force (N) and total
        moment about `point` (N m; e.g. each surface's body com), world, shapes (.., S, 3)."""
        r = self.evaluate(kin, free_flow, strip_flow, point=point, per_strip=False)
        return r.force_total, r.moment_point


class BladeElementModel:
    """One surface: AeroSystem with S = 1 and unbatched-friendly arguments.

    evaluate(origin (3,), R (3, 3), v (3,), omega (3,), acc=None, omega_dot=None, com=None, v_com=None,
    free_flow=None (3,), strip_flow=None (N, 3), point=None) -> AeroResult with per-strip arrays (N, ...)
    and per-surface arrays of shape (1, ...). A leading batch dimension (B, ...) on every argument is
    also accepted; results then carry it.
    """

    def __init__(self, geometry: StripGeometry, params: AeroParams | None = None,
                 model: CoefficientModel | None = None, backend: str = 'numba'):
        self.geometry = geometry
        self.system = AeroSystem([geometry], params, model, backend)

    def evaluate(self, origin, R, v, omega, acc=None, omega_dot=None, com=None, v_com=None,
                 free_flow=None, strip_flow=None, point=None, per_strip=True) -> AeroResult:
        origin = np.asarray(origin, dtype=float)
        add = (lambda a: None if a is None else np.asarray(a, dtype=float)[..., None, :]) 
        kin = SurfaceKinematics(add(origin), np.asarray(R, dtype=float)[..., None, :, :], add(v), add(omega),
                                add(acc), add(omega_dot), add(com), add(v_com))
        return self.system.evaluate(kin, add(free_flow), strip_flow, add(point), per_strip)
