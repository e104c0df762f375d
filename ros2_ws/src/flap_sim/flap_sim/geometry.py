"""`flap geometry MESH --strips N`: a wing mesh (OBJ/STL, metres) -> a blade-element strip table.

The mesh's leading edge lies on a coordinate axis (--axis, default x; the authors' wing_LU.obj has it
on x with the trailing edge at y < 0). The chord direction is the other axis along which the mesh
extends furthest (the third, thinnest one is the thickness and is ignored); the trailing edge is on
the side where the mesh lies. The span runs from the mesh's lowest axis coordinate, or from
--exclude-hinge M (leave out the hinge region below axis coordinate M, m), to its highest. N strips of
width span/N tile it; each strip's chord is the trailing-edge distance from the axis of the mesh's
cross-section at the strip centre (trimesh plane sections: the outline, not a hand-made parser).

Outputs: TABLE.csv with columns x_m,chord_m (strip centres along the axis, chords; with
--layout points the N points including both ends, like the authors' tables); TABLE.npy, the
same (N, 2) array; TABLE.yaml, a block to paste into a robot config; a PNG with the outline and the
strips (--plot, or TABLE.png). load_strip_table() reads the CSV.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flap_msgs_py.errors import UserError

AXES = {'x': 0, 'y': 1, 'z': 2}
MAX_SPAN_M = 2.0        # a flapping wing longer than this is a unit mistake (mm or cm mesh)
MIN_SPAN_M = 1e-3


class GeometryError(UserError, ValueError):
    """The mesh cannot give a strip table; the message says why and what to do."""


@dataclass
class StripTable:
    """Strip centres x_m (along the leading-edge axis, mesh frame; the N points including both ends for
    layout 'points'), chords chord_m, width_m (uniform; point spacing for 'points');
    axis / chord_axis indices; trailing_sign: +1 or -1 (side of the trailing edge along chord_axis);
    area_m2 = sum(chord * width); outline_area_m2: projected mesh area of the kept span."""

    x_m: np.ndarray
    chord_m: np.ndarray
    width_m: float
    axis: int
    chord_axis: int
    trailing_sign: float
    area_m2: float
    outline_area_m2: float
    source: str
    layout: str = 'strips'

    def to_csv(self, path: Path) -> None:
        np.savetxt(path, np.column_stack([self.x_m, self.chord_m]), delimiter=',', header='x_m,chord_m',
                   comments='', fmt='%.9g')

    def yaml_block(self, name: str) -> str:
        names = 'xyz'
        fmt = lambda a: '[' + ', '.join(f'{v:.6g}' for v in a) + ']'  # noqa: E731
        return (f'# strip table from {self.source} (flap geometry), metres\n{name}:\n'
                f'  {"strips" if self.layout == "strips" else "points"}: {len(self.x_m)}\n'
                f'  span_axis: {names[self.axis]}\n'
                f'  chord_axis: {"-" if self.trailing_sign < 0 else "+"}{names[self.chord_axis]}\n'
                f'  width_m: {self.width_m:.9g}\n'
                f'  area_m2: {self.area_m2:.9g}\n'
                f'  x_m: {fmt(self.x_m)}\n'
                f'  chord_m: {fmt(self.chord_m)}\n')


def load_mesh(path: str | Path, scale: float = 1.0):
    """Read an OBJ/STL (or any format trimesh reads) as one triangle mesh, scaled to metres."""
    import trimesh
    p = Path(path)
    if not p.is_file():
        raise GeometryError(f'{p}: mesh file not found. Fix: give the path of an OBJ or STL file')
    try:
        mesh = trimesh.load(str(p), force='mesh')
    except Exception as exc:  # noqa: BLE001 - trimesh raises many types for bad files
        raise GeometryError(f'{p}: cannot read the mesh ({exc}). Fix: give a valid OBJ or STL file') from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0 or len(mesh.vertices) == 0:
        raise GeometryError(f'{p}: the mesh is empty (no triangles). Fix: export the wing surface as triangles')
    if scale != 1.0:
        mesh = mesh.copy()
        mesh.apply_scale(scale)
    return mesh


def strip_table(mesh, n_strips: int, axis: str = 'x', exclude_hinge_m: float | None = None,
                touch_tol_m: float | None = None, source: str = 'mesh', layout: str = 'strips') -> StripTable:
    """Strip table of a mesh whose leading edge lies on `axis` (see module docstring).

    layout: 'strips' (default): N strip centres of width span/N; 'points': N points including both
    ends of the span (the layout of the authors' shipped tables; the end sections are taken a hair,
    1e-6 of the span, inside the mesh), width_m then is the point spacing span/(N-1) and area_m2 the
    trapezoid area.
    touch_tol_m: how far the outline's leading edge may be from the axis (default 2 % of the largest
    chord, at least 0.5 mm); a mesh with more than 10 % of its sections (and more than one) further
    away "does not touch the axis" and is refused."""
    import trimesh
    if n_strips < 1:
        raise GeometryError(f'--strips must be >= 1, got {n_strips}')
    if axis not in AXES:
        raise GeometryError(f'--axis {axis!r}: use one of x, y, z')
    a = AXES[axis]
    V = np.asarray(mesh.vertices, dtype=float)
    lo, hi = V.min(axis=0), V.max(axis=0)
    ext = hi - lo
    others = [k for k in range(3) if k != a]
    ca = max(others, key=lambda k: ext[k])
    start = lo[a] if exclude_hinge_m is None else float(exclude_hinge_m)
    end = hi[a]
    span = end - start
    if ext[a] > MAX_SPAN_M or ext[ca] > MAX_SPAN_M:
        raise GeometryError(f'{source}: the mesh is {ext[a]:.4g} m long along {axis} and {ext[ca]:.4g} m wide: '
                            f'far too big for a flapping wing; it is probably not in metres. '
                            f'Fix: --scale 0.001 for a mesh in mm (0.01 for cm)')
    if span < MIN_SPAN_M:
        raise GeometryError(f'{source}: span along {axis} from {start:.4g} to {end:.4g} m is {span:.3g} m '
                            f'(< {MIN_SPAN_M} m). Fix: check --axis, --exclude-hinge and the mesh units (--scale)')
    side_coord = V[:, ca]
    trailing = -1.0 if abs(side_coord.min()) > abs(side_coord.max()) else 1.0
    if layout == 'strips':
        width = span / n_strips
        centres = start + (np.arange(n_strips) + 0.5) * width
        sample = centres
    elif layout == 'points':
        if n_strips < 2:
            raise GeometryError('--layout points needs --strips >= 2 (both ends of the span)')
        width = span / (n_strips - 1)
        centres = start + np.arange(n_strips) * width
        nudge = 1e-6 * span
        sample = np.clip(centres, start + nudge, end - nudge)
    else:
        raise GeometryError(f'layout {layout!r}: use strips or points')
    normal = np.zeros(3)
    normal[a] = 1.0
    chords = np.empty(n_strips)
    gaps = np.empty(n_strips)
    for i, x in enumerate(sample):
        origin = np.zeros(3)
        origin[a] = x
        seg = trimesh.intersections.mesh_plane(mesh, normal, origin)
        if len(seg) == 0:
            raise GeometryError(f'{source}: the mesh has no cross-section at {axis} = {x:.5g} m (strip {i}). '
                                'Fix: close the gap in the wing outline or change --exclude-hinge')
        c = trailing * seg[:, :, ca].ravel()
        chords[i] = c.max()
        gaps[i] = c.min()
    tol = touch_tol_m if touch_tol_m is not None else max(5e-4, 0.02 * chords.max())
    far = np.abs(gaps) > tol
    # a rounded tip or root may curve away from the axis at a few sections; a mesh whose leading edge
    # is off the axis has most sections away from it
    if far.sum() > max(1, int(0.1 * len(far))):
        i = int(np.argmax(np.abs(gaps)))
        raise GeometryError(f'{source}: the mesh does not touch the {axis} axis: at {axis} = {centres[i]:.5g} m its '
                            f'leading edge is {abs(gaps[i]) * 1e3:.3g} mm from the axis ({int(far.sum())} of '
                            f'{n_strips} strips beyond {tol * 1e3:.3g} mm). Fix: move the mesh so that its leading '
                            'edge lies on the axis, or choose the right --axis')
    if np.any(chords <= 0):
        raise GeometryError(f'{source}: zero chord at some strips. Fix: check --axis')
    # projected outline area of the kept span (for the report): triangles whose centroid is in the span;
    # a closed thin shell projects twice (upper and lower surface)
    tri_all = np.asarray(mesh.triangles)
    tri = tri_all[tri_all[:, :, a].mean(axis=1) >= start][:, :, [a, ca]]
    cross = ((tri[:, 1, 0] - tri[:, 0, 0]) * (tri[:, 2, 1] - tri[:, 0, 1])
             - (tri[:, 2, 0] - tri[:, 0, 0]) * (tri[:, 1, 1] - tri[:, 0, 1]))
    outline_area = 0.5 * np.abs(cross).sum() / (2.0 if mesh.is_watertight else 1.0)
    area = float(np.sum(chords * width)) if layout == 'strips' else float(np.trapezoid(chords, centres))
    return StripTable(centres, chords, width, a, ca, trailing, area, float(outline_area), source, layout)


def plot_table(mesh, table: StripTable, path: Path, reference: tuple[np.ndarray, np.ndarray] | None = None) -> None:
    """PNG of the mesh outline (projected triangles), the strips, and optionally a reference table
    (x points, signed trailing-edge y) drawn over them."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    a, ca, sgn = table.axis, table.chord_axis, table.trailing_sign
    fig, ax = plt.subplots(figsize=(10, 5.5))
    tri = mesh.triangles[:, :, [a, ca]]
    ax.add_collection(PolyCollection(tri, facecolor='0.85', edgecolor='0.75', linewidth=0.3, label='mesh outline'))
    if table.layout == 'strips':
        rects = [[(x - table.width_m / 2, 0), (x + table.width_m / 2, 0), (x + table.width_m / 2, sgn * c),
                  (x - table.width_m / 2, sgn * c)] for x, c in zip(table.x_m, table.chord_m)]
        ax.add_collection(PolyCollection(rects, facecolor='none', edgecolor='tab:blue', linewidth=0.8,
                                         label=f'{len(table.x_m)} strips (width span/N)'))
        ax.plot(table.x_m, sgn * table.chord_m, 'o', color='tab:blue', ms=3, label='strip-centre chords (this tool)')
    else:
        for x, c in zip(table.x_m, table.chord_m):
            ax.plot([x, x], [0, sgn * c], color='tab:blue', lw=0.6)
        ax.plot(table.x_m, sgn * table.chord_m, 'o', color='tab:blue', ms=4, mfc='none',
                label=f'{len(table.x_m)} points incl. both ends (this tool)')
    if reference is not None:
        ax.plot(reference[0], reference[1], 'x-', color='tab:red', ms=4, lw=0.8, label='shipped table (authors)')
    names = 'xyz'
    ax.set_xlabel(f'{names[a]} (m, leading edge axis)')
    ax.set_ylabel(f'{names[ca]} (m, chord)')
    ax.set_aspect('equal')
    ax.autoscale_view()
    span = table.x_m[-1] - table.x_m[0] + (table.width_m if table.layout == 'strips' else 0.0)
    ax.set_title(f'{Path(table.source).name}: span {span:.4f} m, '
                 f'{"strip" if table.layout == "strips" else "trapezoid"} area {table.area_m2 * 1e4:.2f} cm^2, outline {table.outline_area_m2 * 1e4:.2f} cm^2')
    ax.legend(loc='upper center', bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def compare_to_reference(table: StripTable, x_ref: np.ndarray, y_ref: np.ndarray) -> dict:
    """Chord difference at the table's x (reference linearly interpolated there; exact at the
    reference's own points for layout 'points') and area difference (reference: trapezoid area of its
    N points), m and fraction; chord_diff_m per entry."""
    c_ref = np.interp(table.x_m, x_ref, np.abs(y_ref))
    area_ref = float(np.trapezoid(np.abs(y_ref), x_ref))
    return {'max_chord_diff_m': float(np.max(np.abs(table.chord_m - c_ref))), 'chord_diff_m': table.chord_m - c_ref,
            'area_m2': table.area_m2, 'area_ref_m2': area_ref, 'area_rel_diff': table.area_m2 / area_ref - 1.0}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='flap geometry', description=__doc__.split('\n\n')[0])
    ap.add_argument('mesh', help='wing mesh (OBJ, STL, ...), metres unless --scale')
    ap.add_argument('--strips', type=int, required=True, help='number of strips N (width span/N)')
    ap.add_argument('--out', type=Path, help='strip table CSV (x_m,chord_m); also writes .npy and .yaml beside it')
    ap.add_argument('--axis', default='x', choices=sorted(AXES), help='mesh axis the leading edge lies on')
    ap.add_argument('--exclude-hinge', type=float, default=None, metavar='M',
                    help='start the strips at axis coordinate M (m), leaving out the hinge region below it')
    ap.add_argument('--layout', default='strips', choices=('strips', 'points'),
                    help="strips: N strip centres of width span/N (default); points: N points incl. both ends "
                         "(the authors' table layout)")
    ap.add_argument('--scale', type=float, default=1.0, help='factor to metres (0.001 for a mesh in mm)')
    ap.add_argument('--plot', type=Path, help='PNG of the outline and the strips (default: beside --out)')
    ap.add_argument('--compare', nargs=2, metavar=('X_NPY', 'Y_NPY'),
                    help="reference table (N points incl. both ends, signed y), e.g. the authors' _X_pos/_Y_pos.npy")
    ap.add_argument('--name', default='surface', help='key of the YAML block')
    args = ap.parse_args(argv)
    try:
        mesh = load_mesh(args.mesh, args.scale)
        table = strip_table(mesh, args.strips, args.axis, args.exclude_hinge, source=str(args.mesh), layout=args.layout)
    except GeometryError as exc:
        print(f'flap geometry: {exc}', file=sys.stderr)
        return 2
    ref = None
    if args.compare:
        ref = (np.load(args.compare[0]), np.load(args.compare[1]))
    print(f'{args.mesh}: {len(table.x_m)} {args.layout} along {args.axis} from {table.x_m[0]:.6f} m, '
          f'spacing {table.width_m:.6f} m, area {table.area_m2:.6e} m^2, outline area {table.outline_area_m2:.6e} m^2')
    if ref is not None:
        cmp = compare_to_reference(table, *ref)
        print(f'vs reference: max chord difference {cmp["max_chord_diff_m"] * 1e3:.3f} mm, area {cmp["area_m2"]:.6e} '
              f'vs {cmp["area_ref_m2"]:.6e} m^2 ({cmp["area_rel_diff"] * 100:+.3f} %)')
    plot = args.plot
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        table.to_csv(args.out)
        np.save(args.out.with_suffix('.npy'), np.column_stack([table.x_m, table.chord_m]))
        args.out.with_suffix('.yaml').write_text(table.yaml_block(args.name))
        print(f'wrote {args.out}, {args.out.with_suffix(".npy")}, {args.out.with_suffix(".yaml")}')
        plot = plot or args.out.with_suffix('.png')
    else:
        print(table.yaml_block(args.name), end='')
    if plot is not None:
        plot.parent.mkdir(parents=True, exist_ok=True)
        plot_table(mesh, table, plot, ref)
        print(f'wrote {plot}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
