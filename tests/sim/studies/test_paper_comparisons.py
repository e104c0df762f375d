"""The studies that set the simulator beside the paper's text, on reduced runs (body fixed, few cycles):
side wind in the stroke plane, the per-wing force split, the wake delay at the sweeps' lowest
frequency. Each test prints what it measured (pytest -s shows it)."""
from __future__ import annotations

import math

import numpy as np

from flap_sim.aero import load_aero_params
from flap_sim.studies.cli import make_context, run_study
from flap_sim.studies.core import run_cases
from flap_sim.studies.induced_delay import row_for as delay_row
from flap_sim.studies.output import read_csv
from flap_sim.studies.params import load_study_params
from flap_sim.studies.passive_rotation import summarize


def _quick_params():
    p = load_study_params()
    return dict(p, settle_cycles=4, settle_min_s=0.3, average_cycles=4, record_cycles=0)


def test_side_wind_in_the_stroke_plane_makes_the_half_strokes_unequal():
    """15 Hz, 3 m/s: blown along the stroke axis (world Z) every wing's pitch stays symmetric; blown
    from the side (world +Y, in the stroke plane) the two half-strokes differ (the paper: 0.776 /
    -0.492 rad), which half the peak-to-peak would hide."""
    ctx = make_context('passive_rotation', _quick_params(), progress=False)
    specs = [ctx.spec(0, 'axis', 15.0, wind_world_mps=(0.0, 0.0, 3.0)),
             ctx.spec(1, 'side', 15.0, wind_world_mps=(0.0, 3.0, 0.0))]
    axis, side = (summarize(r) for r in run_cases(specs, jobs=1, progress=False))
    for a, s in zip(axis, side):
        print(f"{a['wing']}: along Z {a['pitch_max_rad']:+.3f}/{a['pitch_min_rad']:+.3f} rad, "
              f"side {s['pitch_max_rad']:+.3f}/{s['pitch_min_rad']:+.3f} rad, at stopper {s['stopper_fraction']:.3f}")
        assert abs(a['pitch_max_rad'] + a['pitch_min_rad']) < 0.02
        assert 0.0 <= s['stopper_fraction'] <= 1.0
    assert max(abs(s['pitch_max_rad'] + s['pitch_min_rad']) for s in side) > 0.15


def test_wing_forces_study_splits_each_wings_force(tmp_path):
    """The 10 Hz case end to end: per wing and term a time series and a summary; the wings' terms add
    up to the robot's split, the added-mass peak is printed beside the paper's ~0.08 N."""
    p = _quick_params()
    p['wing_forces'] = dict(p['wing_forces'], cases=p['wing_forces']['cases'][:1], cycles_shown=1)
    ctx = make_context('wing_forces', p, out_dir=tmp_path, jobs=1, progress=False)
    out = run_study(ctx, bag=False)
    rows = read_csv(out.csv)
    summary = read_csv(tmp_path / 'wing_forces_summary.csv')
    assert {r['wing'] for r in summary} == set(ctx.robot.wings)
    assert {'wing_LU_added_mass_N', 'wing_LU_rotational_z_N', 'wing_LU_at_stop', 'wing_LU_pitch_rad'} <= set(rows[0])
    cycles = [float(r['cycle']) for r in rows]
    assert cycles[0] == 0.0 and abs(cycles[-1] - 1.0) < 0.02          # one whole cycle shown
    paper = float(summary[0]['paper_added_mass_peak_N'])
    for r in summary:
        peak = float(r['added_mass_peak_N'])
        print(f"{r['wing']}: added-mass peak {peak:.4f} N (paper {paper:g} N), translational "
              f"{float(r['translational_peak_N']):.4f} N, at stopper {float(r['stopper_fraction']):.3f}")
        assert 0.5 * paper < peak < 2.0 * paper
    # the quasi-steady terms lift (body +Z) on average
    z = {t: sum(float(r[f'{t}_mean_z_N']) for r in summary) for t in ('translational', 'rotational')}
    assert z['translational'] > 0 and z['rotational'] > 0


def test_wake_reaches_the_tails_at_the_lowest_sweep_frequency():
    """5 Hz: the wake delay (~1.1 s) is longer than config/aero.yaml's history; the study case keeps a
    longer one and settles until the wake has arrived, so the tails feel the induced flow."""
    ctx = make_context('induced_delay', _quick_params(), progress=False)
    (res,) = run_cases([ctx.spec(0, '5Hz', 5.0)], jobs=1, progress=False)
    row = delay_row(res)
    print(f"5 Hz: delay {row['delay_s']:.3f} s, settled {res.settle_s:.2f} s, tail |F| at 2f "
          f"{row['tail_force_h2_N']:.2e} N")
    assert row['delay_s'] > load_aero_params().history_capacity_s
    assert res.settle_s >= row['delay_max_s'] + ctx.params['wake_settle_cycles'] / 5.0 - 1e-9
    # without the induced flow the tail's 2f force is ~5e-8 N (the stroke's own flow at the tail only)
    assert row['tail_force_h2_N'] > 1e-6
    assert math.isfinite(row['delay_s']) and np.isfinite(res.delay_s).all()
