"""PNG plots of a run. Every function returns a matplotlib Figure (object API, no pyplot state), so
tests can check titles, labels and lines; `save` writes it. Times in s from the bag's first message.

- `plot_attitude`: ZYX Euler angles (roll, pitch, yaw) of R and R_d, unwrapped (no jumps at +-180 deg),
  and Psi, with the window shaded;
- `plot_path`: 3D path (equal scale on x, y and z) and top view (x-y) against the desired path;
- `plot_commands`: actuator commands (one axis per joint) with their limits;
- `plot_wrench`: total aero force and torque over time;
- `plot_stroke_forces`: the four force components (translational lift, drag, rotational, added mass)
  summed over all strips, over one stroke cycle sampled by /flap/aero/elements (drawn only when the
  elements are published several times per stroke cycle);
- `plot_span_distribution`: the force along the span of each surface at chosen instants.
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

EULER_LABELS = ('roll', 'pitch', 'yaw')
COMPONENTS = ('lift', 'drag', 'rotational', 'added_mass')
COMPONENT_TITLES = {'lift': 'translational lift', 'drag': 'translational drag', 'rotational': 'rotational',
                    'added_mass': 'added mass'}
# field-name prefixes recognised in the per-strip PointCloud2 (first match wins)
COMPONENT_PREFIXES = {'lift': ('lift', 'f_lift', 'ft_lift'), 'drag': ('drag', 'f_drag', 'ft_drag'),
                      'rotational': ('rotational', 'rot', 'f_rot', 'fr'),
                      'added_mass': ('added_mass', 'added', 'f_added', 'f_am', 'fa', 'am')}


def _figure(nrows=1, ncols=1, size=(9.0, 6.0), **kw):
    from matplotlib.figure import Figure
    fig = Figure(figsize=size, layout='constrained')
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def _shade(ax, window):
    if window is not None:
        ax.axvspan(window[0], window[1], color='tab:green', alpha=0.08, lw=0, label='_window')


def save(fig, path, dpi: int = 110) -> Path:
    """Write the figure as PNG; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def euler_series(R: np.ndarray) -> np.ndarray:
    """(n, 3, 3) -> (n, 3) ZYX Euler angles (roll, pitch, yaw) in rad (flap_msgs_py.conversions)."""
    from flap_msgs_py.conversions import euler_zyx_from_rot
    out = np.full((len(R), 3), np.nan)
    for i, r in enumerate(R):
        if np.all(np.isfinite(r)):
            out[i] = euler_zyx_from_rot(r)
    return out


def unwrap_angles(a_rad: np.ndarray) -> np.ndarray:
    """(n, k) angles (rad) unwrapped along n over their finite samples (a jump of more than pi between
    neighbours becomes continuous); NaN stays NaN."""
    out = np.array(a_rad, dtype=float)
    for k in range(out.shape[1]):
        ok = np.isfinite(out[:, k])
        if ok.any():
            out[ok, k] = np.unwrap(out[ok, k])
    return out


def plot_attitude(t_s, R, R_d=None, psi=None, window=None, title='attitude'):
    """ZYX Euler angles (deg, unwrapped) of R (and R_d, dashed) and Psi over time."""
    fig, axes = _figure(4, 1, size=(9.0, 8.0), sharex=True)
    eu = np.degrees(unwrap_angles(euler_series(R)))
    eud = np.degrees(unwrap_angles(euler_series(R_d))) if R_d is not None else None
    for k in range(3):
        ax = axes[k, 0]
        _shade(ax, window)
        ax.plot(t_s, eu[:, k], color='tab:blue', lw=1.0, label=f'{EULER_LABELS[k]}')
        if eud is not None:
            ax.plot(t_s, eud[:, k], color='tab:orange', lw=1.0, ls='--', label=f'{EULER_LABELS[k]} desired')
        ax.set_ylabel(f'{EULER_LABELS[k]} (deg)')
        ax.legend(loc='upper right', fontsize=8)
        ax.grid(True, alpha=0.3)
    ax = axes[3, 0]
    _shade(ax, window)
    if psi is not None:
        ax.plot(t_s, psi, color='tab:red', lw=1.0, label='Psi(R, R_d)')
        ax.legend(loc='upper right', fontsize=8)
    ax.set_ylabel('Psi (-)')
    ax.set_xlabel('time (s)')
    ax.grid(True, alpha=0.3)
    axes[0, 0].set_title(f'{title}: ZYX Euler angles and Psi (shaded: steady-state window)')
    return fig


def plot_path(t_s, p, p_d=None, window=None, title='path'):
    """3D path and top view (x-y) of p (n, 3) against p_d (n, 3), metres, world ENU."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=(11.0, 5.0), layout='constrained')
    ax3 = fig.add_subplot(1, 2, 1, projection='3d')
    ax2 = fig.add_subplot(1, 2, 2)
    ax3.plot(p[:, 0], p[:, 1], p[:, 2], color='tab:blue', lw=1.0, label='actual')
    ax2.plot(p[:, 0], p[:, 1], color='tab:blue', lw=1.0, label='actual')
    if p_d is not None:
        ok = np.all(np.isfinite(p_d), axis=1)
        every = max(1, int(ok.sum()) // 25)   # markers keep a constant setpoint visible
        ax3.plot(p_d[ok, 0], p_d[ok, 1], p_d[ok, 2], color='tab:orange', lw=1.2, ls='--', marker='x',
                 markevery=every, label='desired')
        ax2.plot(p_d[ok, 0], p_d[ok, 1], color='tab:orange', lw=1.2, ls='--', marker='x', markevery=every,
                 label='desired')
    if window is not None:
        m = (t_s >= window[0]) & (t_s <= window[1])
        if m.any():
            ax2.plot(p[m, 0], p[m, 1], color='tab:green', lw=1.4, alpha=0.6, label='actual (window)')
    _equal_3d(ax3, p if p_d is None else np.vstack([p, p_d[np.all(np.isfinite(p_d), axis=1)]]))
    ax3.set_xlabel('x (m)')
    ax3.set_ylabel('y (m)')
    ax3.set_zlabel('z (m)')
    ax3.set_title(f'{title}: 3D path')
    ax3.legend(fontsize=8)
    ax2.set_xlabel('x (m)')
    ax2.set_ylabel('y (m)')
    ax2.set_title(f'{title}: top view')
    ax2.set_aspect('equal', adjustable='datalim')
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8)
    return fig


def _equal_3d(ax, pts: np.ndarray) -> None:
    """One metre is as long on x, y and z: a cube around the points, drawn as a cube."""
    pts = np.asarray(pts, dtype=float)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if pts.size == 0:
        return
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = (lo + hi) / 2.0, max(float(np.max(hi - lo)) / 2.0, np.finfo(float).eps)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))


def plot_commands(commands: dict, limits: dict | None = None, window=None, title='actuator commands'):
    """One axis per joint: command samples over time; dotted lines at the limits."""
    from flap_msgs_py.contract import ACTUATOR_JOINTS, ACTUATOR_UNITS
    names = [j for j in ACTUATOR_JOINTS if j in commands] + sorted(j for j in commands if j not in ACTUATOR_JOINTS)
    fig, axes = _figure(max(1, len(names)), 1, size=(9.0, 1.9 * max(1, len(names)) + 0.8), sharex=True)
    for ax, name in zip(axes[:, 0], names):
        s = commands[name]
        _shade(ax, window)
        ax.step(s.t_s, s['value'], where='post', lw=1.0, color='tab:blue', label=name)
        if limits and name in limits:
            for v in limits[name]:
                ax.axhline(v, color='k', ls=':', lw=0.8)
        ax.set_ylabel(f'{name} ({ACTUATOR_UNITS.get(name, "-")})')
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel('time (s)')
    axes[0, 0].set_title(f'{title} (dotted: limits; shaded: window)')
    return fig


def plot_wrench(t_s, force, torque, window=None, title='aero wrench'):
    """Total aerodynamic force (N) and torque (N m) over time."""
    fig, axes = _figure(2, 1, size=(9.0, 5.5), sharex=True)
    for ax, sig, unit, what in ((axes[0, 0], force, 'N', 'force'), (axes[1, 0], torque, 'N m', 'torque')):
        _shade(ax, window)
        for k, c in enumerate('xyz'):
            ax.plot(t_s, sig[:, k], lw=0.8, label=f'{what} {c}')
        ax.set_ylabel(f'{what} ({unit})')
        ax.legend(loc='upper right', fontsize=8, ncol=3)
        ax.grid(True, alpha=0.3)
    axes[1, 0].set_xlabel('time (s)')
    axes[0, 0].set_title(f'{title} (shaded: window)')
    return fig


# ---------------------------------------------------------------- per-strip elements
def element_components(cloud: np.ndarray) -> dict:
    """{component: (n, 3) force vectors (N)} found in a per-strip cloud's fields by name prefix,
    e.g. lift_x/lift_y/lift_z; components not present are left out."""
    names = cloud.dtype.names or ()
    out = {}
    for comp, prefixes in COMPONENT_PREFIXES.items():
        for pre in prefixes:
            cols = [f'{pre}_{a}' for a in 'xyz']
            if all(c in names for c in cols):
                out[comp] = np.stack([cloud[c].astype(float) for c in cols], axis=1)
                break
    return out


def element_span(cloud: np.ndarray) -> np.ndarray:
    """Spanwise coordinate of each strip (m): a 'span_m' / 'r_m' field if the cloud has one, else the
    distance of each strip's point (x, y, z) from its surface's first strip (the root)."""
    names = cloud.dtype.names or ()
    for f in ('span_m', 'r_m'):
        if f in names:
            return cloud[f].astype(float)
    if all(a in names for a in 'xyz'):
        pts = np.stack([cloud[a].astype(float) for a in 'xyz'], axis=1)
        surf = element_surface(cloud)
        out = np.zeros(len(cloud))
        for sid in np.unique(surf):
            idx = np.flatnonzero(surf == sid)
            out[idx] = np.linalg.norm(pts[idx] - pts[idx[0]], axis=1)
        return out
    if 'strip' in names:
        return cloud['strip'].astype(float)
    return np.arange(len(cloud), dtype=float)


def element_surface(cloud: np.ndarray) -> np.ndarray:
    """Surface id of each strip ('surface' field), else zeros."""
    names = cloud.dtype.names or ()
    return cloud['surface'].astype(int) if 'surface' in names else np.zeros(len(cloud), dtype=int)


def plot_stroke_forces(phase_cycles: np.ndarray, clouds: Sequence[np.ndarray], title='stroke cycle'):
    """The four force components summed over all strips (x, y, z in the cloud's frame), against the
    stroke phase over one cycle (phase_cycles: phase in cycles of each cloud, any offset)."""
    ph = np.asarray(phase_cycles, dtype=float)
    ph = ph - np.floor(ph[0])
    comps = [element_components(c) for c in clouds]
    fig, axes = _figure(2, 2, size=(10.0, 6.5), sharex=True)
    for ax, comp in zip(axes.ravel(), COMPONENTS):
        if all(comp in c for c in comps) and comps:
            tot = np.array([c[comp].sum(axis=0) for c in comps])
            for k, a in enumerate('xyz'):
                ax.plot(ph, tot[:, k], lw=1.0, marker='.', ms=3, label=f'{a}')
            ax.plot(ph, np.linalg.norm(tot, axis=1), lw=1.2, color='k', ls='--', label='|F|')
            ax.legend(fontsize=8, ncol=4)
        else:
            ax.text(0.5, 0.5, 'not in the log', ha='center', va='center', transform=ax.transAxes)
        ax.set_title(COMPONENT_TITLES[comp])
        ax.set_ylabel('force (N)')
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel('stroke phase (cycles)')
    fig.suptitle(f'{title}: force components summed over all strips')
    return fig


def plot_span_distribution(instants: Sequence[tuple[float, np.ndarray]], surface_names: dict | None = None,
                           title='spanwise force'):
    """Total strip force |F| (N, sum of the four components) along the span of each surface, one
    axis per instant; instants: [(t_s, cloud), ...]."""
    n = max(1, len(instants))
    fig, axes = _figure(1, n, size=(4.0 * n + 1.0, 4.2), sharey=True)
    for ax, (t, cloud) in zip(axes[0], instants):
        comps = element_components(cloud)
        tot = sum(comps.values()) if comps else np.zeros((len(cloud), 3))
        mag = np.linalg.norm(tot, axis=1)
        span = element_span(cloud)
        surf = element_surface(cloud)
        for sid in np.unique(surf):
            m = surf == sid
            label = (surface_names or {}).get(int(sid), f'surface {int(sid)}')
            order = np.argsort(span[m])
            ax.plot(span[m][order], mag[m][order], marker='.', lw=1.0, label=label)
        ax.set_title(f't = {t:.3f} s')
        ax.set_xlabel('span position from the root strip (m)')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    axes[0, 0].set_ylabel('strip force |F| (N)')
    fig.suptitle(f'{title}: force along the span')
    return fig
