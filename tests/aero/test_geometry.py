"""`flap geometry`: mesh -> strip table, against the authors' shipped 40-strip wing table."""
import subprocess
import sys

import numpy as np
import pytest

from flap_sim.aero import load_authors_surface, load_strip_table
from flap_sim.geometry import GeometryError, compare_to_reference, load_mesh, main, strip_table


@pytest.fixture(scope='module')
def wing_mesh(reference_dir):
    return load_mesh(reference_dir / 'geometry' / 'wing_LU.obj')


@pytest.fixture(scope='module')
def shipped(reference_dir):
    g = reference_dir / 'geometry'
    return np.load(g / 'SimpleFlapper0Wing40BLE_X_pos.npy'), np.load(g / 'SimpleFlapper0Wing40BLE_Y_pos.npy')


def test_rebuilt_points_match_shipped_table(wing_mesh, shipped):
    x_ref, y_ref = shipped
    table = strip_table(wing_mesh, 40, 'x', exclude_hinge_m=0.0, layout='points')
    np.testing.assert_allclose(table.x_m, x_ref, atol=1e-9)
    cmp = compare_to_reference(table, x_ref, y_ref)
    assert cmp['max_chord_diff_m'] < 2e-3
    assert abs(cmp['area_rel_diff']) < 0.02


def test_rebuilt_strips_match_shipped_table(wing_mesh, shipped):
    x_ref, y_ref = shipped
    table = strip_table(wing_mesh, 40, 'x', exclude_hinge_m=0.0)
    span = x_ref[-1] - x_ref[0]
    assert table.width_m == pytest.approx(span / 40)
    np.testing.assert_allclose(table.x_m, (np.arange(40) + 0.5) * span / 40, atol=1e-12)
    cmp = compare_to_reference(table, x_ref, y_ref)
    # the tip strip's centre lies between the last two shipped points, where the outline curves: the
    # shipped table interpolated linearly there is 3.5 mm short; every other strip agrees within 2 mm
    assert np.all(np.abs(cmp['chord_diff_m'][:-1]) < 2e-3)
    assert abs(cmp['area_rel_diff']) < 0.02
    # the table the simulator loads (shipped table resampled at the centres) agrees the same way
    wing = load_authors_surface('wing')
    np.testing.assert_allclose(wing.leading_edge_m[:, 0], table.x_m, atol=1e-12)
    assert np.all(np.abs(wing.chord_m - table.chord_m)[:-1] < 2e-3)
    assert wing.area_m2 == pytest.approx(table.area_m2, rel=0.02)
    # the mesh's strips follow the chord direction: trailing edge at y < 0, chord axis y
    assert table.trailing_sign == -1.0 and table.chord_axis == 1


def test_hinge_region_is_excluded(wing_mesh):
    full = strip_table(wing_mesh, 40, 'x')
    assert full.x_m[0] < 0.0            # the hinge tab at x < 0 is part of the mesh ...
    cut = strip_table(wing_mesh, 40, 'x', exclude_hinge_m=0.0)
    assert cut.x_m[0] - cut.width_m / 2 == pytest.approx(0.0, abs=1e-12)   # ... and left out on request


def test_cli_writes_csv_npy_yaml_plot(tmp_path, reference_dir, wing_mesh):
    stl = tmp_path / 'wing.stl'
    wing_mesh.export(stl)
    out = tmp_path / 'wing40.csv'
    g = reference_dir / 'geometry'
    rc = main([str(stl), '--strips', '40', '--exclude-hinge', '0', '--out', str(out), '--name', 'wing',
               '--compare', str(g / 'SimpleFlapper0Wing40BLE_X_pos.npy'), str(g / 'SimpleFlapper0Wing40BLE_Y_pos.npy')])
    assert rc == 0
    assert out.read_text().splitlines()[0] == 'x_m,chord_m'
    data = np.loadtxt(out, delimiter=',', skiprows=1)
    assert data.shape == (40, 2)
    np.testing.assert_allclose(np.load(out.with_suffix('.npy')), data, rtol=1e-8)
    import yaml
    block = yaml.safe_load(out.with_suffix('.yaml').read_text())
    assert block['wing']['strips'] == 40 and len(block['wing']['chord_m']) == 40
    png = out.with_suffix('.png')
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b'\x89PNG'
    geom = load_strip_table(out)
    assert geom.n_strips == 40
    assert geom.area_m2 == pytest.approx(load_authors_surface('wing').area_m2, rel=0.02)


def test_empty_mesh_is_refused(tmp_path):
    empty = tmp_path / 'empty.obj'
    empty.write_text('# nothing here\n')
    with pytest.raises(GeometryError, match='empty'):
        load_mesh(empty)
    with pytest.raises(GeometryError, match='not found'):
        load_mesh(tmp_path / 'missing.stl')


def test_mesh_off_the_axis_is_refused(wing_mesh):
    moved = wing_mesh.copy()
    moved.apply_translation([0.0, -0.01, 0.0])
    with pytest.raises(GeometryError, match='does not touch the x axis.*Fix'):
        strip_table(moved, 40, 'x', exclude_hinge_m=0.0)
    with pytest.raises(GeometryError, match='span along z'):      # z is the wing's thickness
        strip_table(wing_mesh, 20, 'z')


def test_wrong_unit_is_refused(tmp_path, wing_mesh):
    big = wing_mesh.copy()
    big.apply_scale(1000.0)       # a wing in mm read as metres: 135 m long
    with pytest.raises(GeometryError, match=r'not in metres.*--scale 0\.001'):
        strip_table(big, 40, 'x')
    path = tmp_path / 'wing_mm.stl'
    big.export(path)
    # the command says so too, with exit code 2, and --scale fixes it
    proc = subprocess.run([sys.executable, '-m', 'flap_sim.geometry', str(path), '--strips', '10'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and '--scale 0.001' in proc.stderr
    assert main([str(path), '--strips', '10', '--scale', '0.001', '--exclude-hinge', '0']) == 0
