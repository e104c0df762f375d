"""AeroSystem: several lifting surfaces (any strip counts) of B robots evaluated in one call.

Inputs are the rigid-body kinematics of each surface frame (world frame, SI units); the kernel
computes every strip point's velocity itself. See README.md in this folder for the exact API.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np

from . import kernel as K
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
    velocity, used only by strip_velocity='wing_com_plus_offset' (None otherwise);
    free_flow: (.., 3) m/s wind at each surface (None = still air); point: (.., 3) m moment reference
    per surface for `moment_point` (None = the origin).

    AeroSystem.new_kinematics() gives one whose arrays are views into one packed buffer: fill them in
    place each step (kin.origin[...] = ...) and evaluate() hands the buffer to the kernel without copies.
    """

    origin: np.ndarray
    R: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    acc: np.ndarray | None = None
    omega_dot: np.ndarray | None = None
    com: np.ndarray | None = None
    v_com: np.ndarray | None = None
    free_flow: np.ndarray | None = None
    point: np.ndarray | None = None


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
    axes: np.ndarray            # (S, 3, 3) rows: span, chord, normal axis (surface frame)
    point_basis: np.ndarray     # (M, 3) strip points' components along span, chord, normal axis

    @property
    def point_basis_t(self) -> np.ndarray:
        """(3, M) C-contiguous copy of point_basis (the kernel's layout)."""
        t = self.__dict__.get('_pbt')
        if t is None:
            t = np.ascontiguousarray(self.point_basis.T)
            object.__setattr__(self, '_pbt', t)
        return t

    @classmethod
    def from_surfaces(cls, surfaces: Sequence[StripGeometry]) -> 'SystemGeometry':
        counts = [g.n_strips for g in surfaces]
        start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        axes = np.array([[g.span_axis, g.chord_axis, g.normal_axis] for g in surfaces])
        pb = np.concatenate([g.leading_edge_m @ ax.T for g, ax in zip(surfaces, axes)])
        return cls(np.ascontiguousarray(np.concatenate([g.leading_edge_m for g in surfaces])),
                   np.ascontiguousarray(np.concatenate([g.chord_m for g in surfaces])),
                   np.ascontiguousarray(np.concatenate([g.width_m for g in surfaces])),
                   np.repeat(np.arange(len(surfaces)), counts).astype(np.int64), start,
                   np.ascontiguousarray(np.array([g.span_axis for g in surfaces])),
                   np.ascontiguousarray(np.array([g.chord_axis for g in surfaces])),
                   np.ascontiguousarray(axes), np.ascontiguousarray(pb))


@dataclass(frozen=True)
class KernelParams:
    rho: float
    c_r: float
    model: CoefficientModel
    harmonic: np.ndarray
    lee_form: bool              # harmonic is l1 sin 2a, d0 - d1 cos 2a: the kernel skips trigonometric calls
    cop_rotational: float
    cop_added_mass: float
    cop_mirror_angle: bool
    authors_velocity: bool
    min_speed: float
    packed: np.ndarray          # (PARAM_COLS,) for the kernel

    @classmethod
    def from_params(cls, p: AeroParams, model: CoefficientModel | None = None) -> 'KernelParams':
        m = model if model is not None else p.coefficient_model_object()
        harm = np.array(m.harmonic if m.harmonic is not None else np.full(8, np.nan), dtype=float)
        lee = bool(np.all(np.isfinite(harm)) and harm[0] == 0 and harm[2] == 2 and harm[3] == 0
                   and harm[6] == 2 and harm[7] == 0)
        c_r = rotational_coefficient(p.x0_hat)
        packed = np.zeros(K.PARAM_COLS)
        packed[K.P_RHO], packed[K.P_C_R] = p.rho_kg_m3, c_r
        packed[K.P_HARM:K.P_HARM + 8] = harm
        packed[K.P_COP_R], packed[K.P_COP_A], packed[K.P_MIN_SPEED] = p.cop_rotational, p.cop_added_mass, p.min_speed_m_s
        return cls(p.rho_kg_m3, c_r, m, harm, lee, p.cop_rotational, p.cop_added_mass,
                   p.cop_translational_mirror == 'angle', p.strip_velocity == 'wing_com_plus_offset', p.min_speed_m_s,
                   packed)


_KIN_FIELDS = (('origin', K.K_ORIGIN, (3,)), ('R', K.K_R, (3, 3)), ('v', K.K_V, (3,)), ('omega', K.K_OMEGA, (3,)),
               ('acc', K.K_ACC, (3,)), ('omega_dot', K.K_OMEGA_DOT, (3,)), ('com', K.K_COM, (3,)),
               ('v_com', K.K_V_COM, (3,)), ('free_flow', K.K_FLOW, (3,)), ('point', K.K_POINT, (3,)))
_STRIP_FIELDS = (('point', K.S_POINT, 3), ('u_w', K.S_UW, 3), ('alpha', K.S_ALPHA, 0), ('alpha_dot', K.S_ALPHA_DOT, 0),
                 ('cop_fraction', K.S_D_T, 0), ('lift', K.S_LIFT, 3), ('drag', K.S_DRAG, 3),
                 ('rotational', K.S_ROT, 3), ('added_mass', K.S_AM, 3), ('moment', K.S_MOMENT, 3))
_SURF_FIELDS = (('force_total', K.T_FORCE, 3), ('moment_origin', K.T_MOMENT_ORIGIN, 3),
                ('moment_point', K.T_MOMENT_POINT, 3), ('hinge_moment', K.T_HINGE, 0), ('lift_total', K.T_LIFT, 3),
                ('span_axis', K.T_SPAN, 3), ('chord_axis', K.T_CHORD, 3), ('normal_axis', K.T_NORMAL, 3))
_FIELD_INDEX = {name: (col, n) for name, col, n in _STRIP_FIELDS}
_SURF_INDEX = {name: (col, n) for name, col, n in _SURF_FIELDS}


def _views(packed: np.ndarray, fields) -> dict:
    return {name: (packed[..., col] if n == 0 else packed[..., col:col + n]) for name, col, n in fields}


class AeroResult:
    """Output of AeroSystem.evaluate. Leading shape (B,) if the input was batched, else none.

    Per strip (.., M, ...), world frame, strips of surface s at AeroSystem.slices[s]:
      point (m, leading-edge point), u_w (m/s, relative flow without spanwise part), alpha (rad),
      alpha_dot (rad/s), lift, drag, rotational, added_mass (N, force vectors), cop_fraction
      (translational centre of pressure, fraction of the chord from the leading edge),
      cop_translational, cop_rotational, cop_added_mass (m, world points where each force acts),
      force (N, their sum), moment (N m, about the surface origin).
    Per surface (.., S, ...): force_total (N), moment_origin (N m about the surface origin),
      moment_point (N m about the kinematics' `point`, default the origin), hinge_moment
      (N m, moment_origin . span axis), lift_total (N, translational lift: drives the induced flow),
      span_axis, chord_axis, normal_axis (unit vectors, world).
    Arrays are read lazily (views into the kernel's packed output; the centres of pressure and
    `force` are computed on first access). With per_strip=False the per-strip ones are None. With
    AeroSystem(reuse_buffers=True) the next evaluate call overwrites them: copy() what you keep.
    """

    PER_STRIP = ('point', 'u_w', 'alpha', 'alpha_dot', 'lift', 'drag', 'rotational', 'added_mass', 'cop_fraction',
                 'cop_translational', 'cop_rotational', 'cop_added_mass', 'force', 'moment')
    PER_SURFACE = ('force_total', 'moment_origin', 'moment_point', 'hinge_moment', 'lift_total', 'span_axis',
                   'chord_axis', 'normal_axis')

    def __init__(self, system: 'AeroSystem | None', batched: bool, origin: np.ndarray, strip=None, surf=None,
                 arrays: dict | None = None):
        self._system = system
        self.batched = batched
        self._origin = origin
        self._strip = strip          # packed (B, STRIP_COLS, M) or None
        self._surf = surf            # packed (B, S, SURF_COLS)
        self._arrays = {} if arrays is None else dict(arrays)
        self._derived: dict = {}     # computed from the packed output (cleared when it is overwritten)

    def _raw(self, name):
        if name in self._arrays:
            return self._arrays[name]
        if name in _SURF_INDEX:
            col, n = _SURF_INDEX[name]
            return self._surf[..., col] if n == 0 else self._surf[..., col:col + n]
        if self._strip is None:
            return None
        if name in _FIELD_INDEX:
            col, n = _FIELD_INDEX[name]       # packed (B, STRIP_COLS, M)
            return self._strip[:, col, :] if n == 0 else self._strip[:, col:col + n, :].transpose(0, 2, 1)
        return self._derive(name)

    def _derive(self, name):
        if name in self._derived:
            return self._derived[name]
        sys_ = self._system
        if name == 'force':
            v = self._raw('lift') + self._raw('drag') + self._raw('rotational') + self._raw('added_mass')
        else:
            frac = {'cop_translational': None, 'cop_rotational': sys_.kparams.cop_rotational,
                    'cop_added_mass': sys_.kparams.cop_added_mass}[name]
            chord_w = self._raw('chord_axis')[:, sys_.geometry.strip_surface]
            d = self._raw('cop_fraction') if frac is None else frac
            v = self._raw('point') + (d * sys_.geometry.chord)[..., None] * chord_w
        self._derived[name] = v
        return v

    def __getattr__(self, name):
        # called only when `name` is not an instance attribute yet: the first access makes the view
        # (or derived array) and stores it as one, so later accesses are plain attribute reads
        if name in _RESULT_NAMES:
            a = self._raw(name)
            if a is not None and not self.batched:
                a = a[0]
            if a is not None:
                self.__dict__[name] = a
            return a
        raise AttributeError(name)

    def _overwritten(self) -> None:
        """The packed buffers were refilled: forget the arrays derived from them (views stay valid)."""
        for name in self._derived:
            self.__dict__.pop(name, None)
        self._derived.clear()

    def moment_about(self, point) -> np.ndarray:
        """Total moment of each surface about `point` (world, m; shape (3,), (.., S, 3) or (.., 1, 3)), N m."""
        p = np.asarray(point, dtype=float)
        origin = self._origin if self.batched else self._origin[0]
        if p.ndim == 1:
            p = p.reshape((1,) * (self.force_total.ndim - 1) + (3,))
        return self.moment_origin + np.cross(origin - p, self.force_total)

    def surface(self, s: int) -> dict:
        """Per-strip arrays of surface s (views)."""
        sl = self._system.slices[s]
        out = {}
        for k in self.PER_STRIP:
            a = getattr(self, k)
            if a is not None:
                out[k] = a[..., sl] if k in ('alpha', 'alpha_dot', 'cop_fraction') else a[..., sl, :]
        return out

    def translational_lift(self, surfaces: Sequence[int] | None = None) -> np.ndarray:
        """Sum of translational lift over the given surfaces (default all), N, world: (.., 3)."""
        lt = self.lift_total if surfaces is None else self.lift_total[..., list(surfaces), :]
        return lt.sum(axis=-2)

    def copy(self) -> 'AeroResult':
        """A copy that later evaluate calls do not overwrite."""
        arrays = {}
        for k in self.PER_STRIP + self.PER_SURFACE:
            a = self._raw(k)
            if a is not None:
                arrays[k] = np.array(a)
        return AeroResult(self._system, self.batched, np.array(self._origin), arrays=arrays)


_RESULT_NAMES = frozenset(AeroResult.PER_STRIP + AeroResult.PER_SURFACE)


class AeroSystem:
    """Blade-element aerodynamics of several surfaces (e.g. 4 wings of 40 strips + 2 tails of 20).

    surfaces: StripGeometry per surface (order = the S axis of the kinematics); params: AeroParams
    (default: config/aero.yaml); model: a CoefficientModel overriding params.coefficient_model;
    backend: 'numba' (compiled, default) or 'numpy' (the reference); reuse_buffers: return results in
    buffers kept by the system (no allocation per call; the next call of the same batch size and
    per_strip setting overwrites them).
    """

    def __init__(self, surfaces: Sequence[StripGeometry], params: AeroParams | None = None,
                 model: CoefficientModel | None = None, backend: str = 'numba', reuse_buffers: bool = False):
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
        self.reuse_buffers = bool(reuse_buffers)
        self.n_surfaces = len(self.surfaces)
        self.n_strips = int(self.geometry.start[-1])
        st = self.geometry.start
        self.slices = [slice(int(st[s]), int(st[s + 1])) for s in range(self.n_surfaces)]
        self._packed_kins: dict = {}             # id(kin) -> (kin, packed buffer) for new_kinematics()
        self._scratch: dict = {}
        self._outputs: dict = {}
        self._fast: dict = {}                   # (id(kin), per_strip) -> (kin, kernel args, result)
        kp = self.kparams
        self._par = K.pack_parameters(kp.packed, self.geometry.axes)
        self._flags = ((K.F_LEE if kp.lee_form else 0) | (K.F_MIRROR_ANGLE if kp.cop_mirror_angle else 0)
                       | (K.F_AUTHORS if kp.authors_velocity else 0))
        self._no_flow = np.zeros((1, 1, 3))

    # -- inputs -----------------------------------------------------------------------------------
    def new_kinematics(self, batch: int | None = None) -> SurfaceKinematics:
        """Zeroed kinematics (R = identity) for `batch` robots (None: unbatched, arrays (S, ...)) whose
        arrays are views into one packed buffer; fill them in place and pass to evaluate (fastest)."""
        B = 1 if batch is None else int(batch)
        packed = np.zeros((B, self.n_surfaces, K.KIN_COLS))
        packed[..., K.K_R:K.K_R + 9] = np.eye(3).ravel()
        view = packed if batch is not None else packed[0]
        lead = view.shape[:-1]
        kin = SurfaceKinematics(*[view[..., col:col + int(np.prod(shp))].reshape(lead + shp) if len(shp) == 2
                                  else view[..., col:col + 3] for _, col, shp in _KIN_FIELDS])
        assert np.shares_memory(kin.R, packed)
        self._packed_kins[id(kin)] = (kin, packed)
        return kin

    def _packed_of(self, kin: SurfaceKinematics):
        """The packed buffer behind kinematics made by new_kinematics (a NamedTuple cannot be changed
        in place, so the tuple's identity is enough), else None."""
        entry = self._packed_kins.get(id(kin))
        return entry[1] if entry is not None and entry[0] is kin else None

    def _pack(self, kin: SurfaceKinematics) -> tuple[np.ndarray, bool]:
        origin = np.asarray(kin.origin, dtype=np.float64)
        batched = origin.ndim == 3
        if origin.ndim not in (2, 3) or origin.shape[-2:] != (self.n_surfaces, 3):
            raise ValueError(f'AeroSystem.evaluate: origin has shape {origin.shape}, expected (B, {self.n_surfaces}, 3) '
                             f'or ({self.n_surfaces}, 3) (B robots x {self.n_surfaces} surfaces)')
        B = origin.shape[0] if batched else 1
        packed = self._scratch.get(B)
        if packed is None:
            packed = self._scratch[B] = np.empty((B, self.n_surfaces, K.KIN_COLS))
        authors = self.kparams.authors_velocity
        for (name, col, shp), value in zip(_KIN_FIELDS, kin):
            width = int(np.prod(shp))
            if value is None:
                if name == 'R' or name == 'origin' or name == 'v' or name == 'omega' or \
                        (authors and name in ('com', 'v_com')):
                    extra = ' (strip_velocity=wing_com_plus_offset)' if name in ('com', 'v_com') else ''
                    raise ValueError(f'AeroSystem.evaluate: {name}{extra} is required')
                packed[..., col:col + width] = 0.0
                continue
            a = np.asarray(value, dtype=np.float64)
            want = ((B,) if batched else ()) + (self.n_surfaces,) + shp
            if a.shape != want:
                raise ValueError(f'AeroSystem.evaluate: {name} has shape {a.shape}, expected {want} '
                                 f'(B robots x {self.n_surfaces} surfaces)')
            packed[..., col:col + width] = a.reshape(a.shape[:len(want) - len(shp)] + (width,))
        return packed, batched

    # -- evaluation -------------------------------------------------------------------------------
    def evaluate(self, kin: SurfaceKinematics, free_flow=None, strip_flow=None, point=None,
                 per_strip: bool = True) -> AeroResult:
        """Forces of all strips. kin: SurfaceKinematics with (B, S, ...) or (S, ...) arrays (world);
        free_flow: (B, S, 3) / (S, 3) wind at each surface, m/s (overrides kin.free_flow); strip_flow:
        (B, M, 3) / (M, 3) extra flow per strip (e.g. delayed induced flow), summed with the free flow;
        point: (B, S, 3) / (S, 3) moment reference per surface (overrides kin.point; default origin);
        per_strip=False skips the per-strip outputs (totals only)."""
        fast = self._fast.get((id(kin), per_strip))
        if fast is not None and fast[0] is kin and free_flow is None and strip_flow is None and point is None:
            # packed kinematics + reused buffers: everything but the kernel call is prepared
            result = fast[2]
            K.blade_elements(*fast[1])
            if result._derived:
                result._overwritten()
            return result
        packed = self._packed_of(kin)
        if packed is not None:
            batched = kin.origin.ndim == 3
            if free_flow is not None:
                packed[..., K.K_FLOW:K.K_FLOW + 3] = free_flow
            if point is not None:
                packed[..., K.K_POINT:K.K_POINT + 3] = point
            point_given = True
        else:
            if free_flow is not None or point is not None:
                kin = kin._replace(free_flow=kin.free_flow if free_flow is None else free_flow,
                                   point=kin.point if point is None else point)
            packed, batched = self._pack(kin)
            point_given = kin.point is not None
        B, S, M = packed.shape[0], self.n_surfaces, self.n_strips
        if strip_flow is not None:
            fm = np.asarray(strip_flow, dtype=np.float64)
            if fm.shape != ((B,) if batched else ()) + (M, 3):
                raise ValueError(f'AeroSystem.evaluate: strip_flow has shape {fm.shape}, expected '
                                 f'{((B,) if batched else ()) + (M, 3)}')
            fm = np.ascontiguousarray(fm.reshape(B, M, 3))
        else:
            fm = self._no_flow
        if self.backend == 'numpy':
            return self._evaluate_numpy(packed, fm if strip_flow is not None else np.zeros((B, M, 3)),
                                        point_given, batched, per_strip)
        key = (B, per_strip)
        cached = self._outputs.get(key) if self.reuse_buffers else None
        if cached is not None:
            out_strip, out_surf, result = cached
        else:
            out_strip = np.empty((B, K.STRIP_COLS, M) if per_strip else (1, K.STRIP_COLS, 1))
            out_surf = np.empty((B, S, K.SURF_COLS))
            result = None
        g = self.geometry
        flags = (self._flags | (K.F_STRIP_FLOW if strip_flow is not None else 0) | (K.F_POINT if point_given else 0)
                 | (K.F_PER_STRIP if per_strip else 0))
        args = (g.point_basis_t, g.chord, g.width, g.start, self._par, flags, packed, fm, out_strip, out_surf)
        K.blade_elements(*args)
        if result is None:
            result = AeroResult(self, batched, packed[..., K.K_ORIGIN:K.K_ORIGIN + 3],
                                out_strip if per_strip else None, out_surf)
            if self.reuse_buffers:
                self._outputs[key] = (out_strip, out_surf, result)
        if self.reuse_buffers and strip_flow is None and self._packed_of(kin) is not None:
            self._fast[(id(kin), per_strip)] = (kin, args, result)
        elif result._derived:
            result._overwritten()
        return result

    def kernel_call(self, kin: SurfaceKinematics, per_strip: bool = False) -> tuple[tuple, AeroResult]:
        """(args, result) of evaluate(kin, per_strip=per_strip) for kinematics from new_kinematics on a
        system with reuse_buffers (numba backend): `K.blade_elements(*args)` fills `result` exactly as
        that evaluate call does (then call result._overwritten() if result._derived). For callers that
        run the kernel from compiled code; the buffers are the ones evaluate uses."""
        if self.backend != 'numba' or not self.reuse_buffers or self._packed_of(kin) is None:
            raise ValueError('AeroSystem.kernel_call: needs the numba backend, reuse_buffers=True and '
                             'kinematics from new_kinematics')
        fast = self._fast.get((id(kin), per_strip))
        if fast is not None and fast[0] is kin:
            return fast[1], fast[2]
        packed = self._packed_of(kin)
        B, S, M = packed.shape[0], self.n_surfaces, self.n_strips
        key = (B, per_strip)
        cached = self._outputs.get(key)
        if cached is not None:
            out_strip, out_surf, result = cached
        else:
            out_strip = np.empty((B, K.STRIP_COLS, M) if per_strip else (1, K.STRIP_COLS, 1))
            out_surf = np.empty((B, S, K.SURF_COLS))
            result = AeroResult(self, kin.origin.ndim == 3, packed[..., K.K_ORIGIN:K.K_ORIGIN + 3],
                                out_strip if per_strip else None, out_surf)
            self._outputs[key] = (out_strip, out_surf, result)
        g = self.geometry
        flags = self._flags | K.F_POINT | (K.F_PER_STRIP if per_strip else 0)
        args = (g.point_basis_t, g.chord, g.width, g.start, self._par, flags, packed, self._no_flow, out_strip, out_surf)
        self._fast[(id(kin), per_strip)] = (kin, args, result)
        return args, result

    def _evaluate_numpy(self, packed, fm, point_given, batched, per_strip):
        v = _views(packed, [(n, c, int(np.prod(s))) for n, c, s in _KIN_FIELDS])
        kin = {k: np.ascontiguousarray(a) for k, a in v.items()}
        kin['R'] = kin['R'].reshape(kin['R'].shape[:-1] + (3, 3))
        point = kin['point'] if point_given else kin['origin']
        out = reference_evaluate(self.geometry, self.kparams, kin, kin['free_flow'], fm, point)
        if not per_strip:
            out = {n: out[n] for n in AeroResult.PER_SURFACE}
        return AeroResult(self, batched, kin['origin'], arrays=out)

    def force_and_moment(self, kin: SurfaceKinematics, point=None, free_flow=None, strip_flow=None):
        """Cheap path for applying the wrench once per body: per surface total force (N) and total
        moment about `point` (N m; e.g. each surface's body com; default kin.point), world, (.., S, 3)."""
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
        add = (lambda a: None if a is None else np.asarray(a, dtype=float)[..., None, :])  # noqa: E731
        kin = SurfaceKinematics(add(origin), np.asarray(R, dtype=float)[..., None, :, :], add(v), add(omega),
                                add(acc), add(omega_dot), add(com), add(v_com), add(free_flow), add(point))
        return self.system.evaluate(kin, strip_flow=strip_flow, per_strip=per_strip)
