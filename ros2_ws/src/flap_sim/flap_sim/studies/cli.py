"""`flap study NAME`: argument parsing and the study driver (build cases -> run -> reduce -> write)."""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from . import induced_delay, passive_rotation, substeps, trim, wing_forces, wrench
from .context import StudyContext
from .core import CaseFailure, default_jobs, run_cases
from .output import write_csv, write_study_bag
from flap_msgs_py.config import ConfigError
from flap_msgs_py.errors import UserError

from .params import STRIP_VELOCITY_CHOICES, load_study_params

class StudyError(UserError, RuntimeError):
    """A study produced no result."""


STUDIES = ('passive_rotation', 'wing_forces', 'induced_delay', 'averaged_wrench', 'rudder_wrench', 'free_flow', 'trim', 'substeps')


@dataclass
class StudyOutput:
    """Paths a study wrote and the figures it found (summary: study-specific dict)."""

    name: str
    csv: Path
    png: Path
    bag: Path | None
    rows: list
    summary: dict
    wall_s: float


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='flap study', description=__doc__.split('\n')[0])
    p.add_argument('name', choices=STUDIES + ('all',), help='which study (all: every study but substeps, trim first)')
    p.add_argument('--out', default='studies_out', help='output folder (default: ./studies_out)')
    p.add_argument('--strip-velocity', choices=STRIP_VELOCITY_CHOICES, default=None,
                   help="strip velocity convention (default: config's, strip_point); wing_com_plus_offset "
                        "is the authors' convention, for comparison with the published figures")
    p.add_argument('--jobs', type=int, default=None, help=f'worker processes (default: cores, {default_jobs()})')
    p.add_argument('--robot', default=None, help='robot name or config path (default: config/studies.yaml robot)')
    p.add_argument('--config', default=None, help='study parameter file (default: config/studies.yaml)')
    p.add_argument('--write-config', action='store_true',
                   help="trim: also store f_hover and the band in the robot config's flight block "
                        "(default: DIR/trim.yaml only)")
    p.add_argument('--no-write-config', action='store_true', help=argparse.SUPPRESS)   # the default; accepted
    p.add_argument('--no-bag', action='store_true', help="don't write the study's MCAP")
    p.add_argument('--quiet', action='store_true', help='no progress bar')
    return p


def make_context(name: str, params: dict, robot: str | None = None, strip_velocity: str | None = None,
                 out_dir: str | Path = 'studies_out', jobs: int | None = None, progress: bool = True) -> StudyContext:
    from .harness import robot_facts
    facts = robot_facts(robot or params['robot'])
    return StudyContext(name=name, params=params, robot=facts,
                        strip_velocity=strip_velocity or params['strip_velocity'],
                        out_dir=Path(out_dir), jobs=jobs, progress=progress)


def run_study(ctx: StudyContext, write_config: bool = False, bag: bool = True) -> StudyOutput:
    """Run one study end to end; returns what it wrote. write_config: trim also stores f_hover and the
    band in the robot config's flight block (strip_point convention only)."""
    t0 = time.perf_counter()
    name = ctx.name
    ctx.out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = ctx.out_dir / f'{name}.csv'
    png_path = ctx.out_dir / f'{name}.png'
    summary: dict = {}
    if name == 'substeps':               # its own runs (substep counts, linearisation), no CaseSpecs
        rows = substeps.run(ctx.params, ctx.robot.config_path, ctx.robot.f_hover_hz)
        write_csv(csv_path, substeps.COLUMNS, rows)
        summary['table'] = substeps.format_table(rows)
        return StudyOutput(name, csv_path, None, None, rows, summary, time.perf_counter() - t0)
    if name == 'passive_rotation':
        specs = passive_rotation.build(ctx)
    elif name == 'wing_forces':
        specs = wing_forces.build(ctx)
    elif name == 'induced_delay':
        specs = induced_delay.build(ctx)
    elif name == 'averaged_wrench':
        specs = wrench.build_averaged_wrench(ctx)
    elif name == 'rudder_wrench':
        specs = wrench.build_rudder_wrench(ctx)
    elif name == 'free_flow':
        specs = wrench.build_free_flow(ctx)
    elif name == 'trim':
        specs = trim.build(ctx)
    else:
        raise ValueError(f'unknown study {name!r}; choose one of {STUDIES}')
    results = run_cases(specs, jobs=ctx.jobs, progress=ctx.progress, desc=name)
    if name == 'trim':
        results += trim.extend_until_weight(ctx, results)
    failed = [r for r in results if isinstance(r, CaseFailure)]
    results = [r for r in results if not isinstance(r, CaseFailure)]
    for f in failed:
        ctx.notes.append(f'case {f.spec.label} left out: {f.reason}')
    if not results:
        raise StudyError(f'flap study {name}: every case failed; first: {failed[0].reason}')

    if name == 'passive_rotation':
        cols, rows, srows = passive_rotation.reduce(ctx, results)
        write_csv(ctx.out_dir / f'{name}_summary.csv', passive_rotation.SUMMARY_COLUMNS, srows)
        passive_rotation.plot(ctx, results, srows, png_path)
        summary['pitch'] = srows
        by_case = {}
        for r in srows:
            by_case.setdefault(r['case'], {}).update({f"{r['wing']}_{k}": v for k, v in r.items()
                                                      if k not in ('case', 'wing')})
    elif name == 'wing_forces':
        cols, rows, srows = wing_forces.reduce(ctx, results)
        write_csv(ctx.out_dir / f'{name}_summary.csv', wing_forces.SUMMARY_COLUMNS, srows)
        wing_forces.plot(ctx, results, srows, png_path)
        summary['wings'] = srows
        by_case = {}
        for r in srows:
            by_case.setdefault(r['case'], {}).update({f"{r['wing']}_{k}": v for k, v in r.items()
                                                      if k not in ('case', 'wing')})
    elif name == 'induced_delay':
        cols, rows = induced_delay.reduce(ctx, results)
        fit_rows, fit = induced_delay.inverse_square_table(rows)
        write_csv(ctx.out_dir / f'{name}_summary.csv', induced_delay.SUMMARY_COLUMNS, fit_rows)
        induced_delay.plot(ctx, rows, png_path, fit)
        summary['fit'] = fit
        summary['table'] = fit_rows
        by_case = {r.spec.label: row for r, row in zip(results, rows)}
    elif name == 'trim':
        cols, rows = trim.reduce(ctx, results)
        cmd = f'flap study trim --robot {ctx.robot.name} --strip-velocity {ctx.strip_velocity}'
        snippet = trim.trim_snippet(ctx, rows, cmd)
        (ctx.out_dir / 'trim.yaml').write_text(
            __import__('yaml').safe_dump(snippet or {'trim': None}, sort_keys=False))
        trim.plot(ctx, rows, snippet, png_path)
        summary['snippet'] = snippet
        summary['table'] = trim.thrust_table(rows, ctx.robot.weight_N)
        if snippet and write_config and ctx.strip_velocity == 'strip_point':
            summary['trim_file'] = trim.write_flight_block(Path(ctx.robot.config_path), snippet)
            from .harness import _robot
            _robot.cache_clear()   # later studies of this process read the new f_hover
        by_case = {r.spec.label: row for r, row in zip(results, rows)}
    else:
        extra = {'averaged_wrench': ['pitch_cmd_rad', 'yaw_cmd_rad', 'bias_left_rad', 'bias_right_rad'],
                 'rudder_wrench': ['roll_cmd_rad'],
                 'free_flow': ['flow_x_mps', 'flow_y_mps', 'flow_z_mps']}[name]
        cols, rows = wrench.reduce_wrench(ctx, results, extra)
        title = {'averaged_wrench': 'cycle-averaged wrench, wing-bias cases a..i (docs/model.md 4.7)',
                 'rudder_wrench': 'cycle-averaged wrench, rudder (roll command) cases',
                 'free_flow': f'cycle-averaged wrench in free flow {ctx.params["free_flow"]["speed"]:g} m/s '
                              f'along body axes'}[name]
        wrench.plot_wrench(ctx, rows, png_path, title)
        by_case = {r.spec.label: row for r, row in zip(results, rows)}
    write_csv(csv_path, cols, rows)
    bag_path = write_study_bag(ctx.out_dir, name, results, by_case) if bag else None
    return StudyOutput(name, csv_path, png_path, bag_path, rows, summary, time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return _main(args)
    except ConfigError as exc:   # bad robot name, bad study config: say which key and the fix
        print(f'flap study: {exc}', file=sys.stderr)
        return 2


def _main(args) -> int:
    params = load_study_params(args.config)
    names = (['trim'] + [s for s in STUDIES if s not in ('trim', 'substeps')]) if args.name == 'all' else [args.name]
    for name in names:
        ctx = make_context(name, params, args.robot, args.strip_velocity, args.out, args.jobs, not args.quiet)
        try:
            out = run_study(ctx, write_config=args.write_config and not args.no_write_config, bag=not args.no_bag)
        except StudyError as exc:
            print(exc, file=sys.stderr)
            return 1
        except SystemExit as exc:  # a study that does not apply to this robot
            print(exc, file=sys.stderr)
            if args.name != 'all':
                return 2
            continue
        print(f'{name}: wrote {out.csv}' + (f', {out.png}' if out.png else '') + (f', {out.bag}' if out.bag else '')
              + f' in {out.wall_s:.1f} s')
        for note in ctx.notes:
            print(f'  note: {note}')
        if name == 'trim':
            print(out.summary['table'])
            sn = out.summary['snippet']
            if sn:
                print(f"  f_hover = {sn['trim']['f_hover']:.3f} Hz, band {sn['trim']['frequency_band']} Hz")
                if 'trim_file' in out.summary:
                    print(f"  stored in {out.summary['trim_file']}")
            else:
                print('  thrust never crosses the weight on this grid: no hover frequency')
        if name == 'substeps':
            print(out.summary['table'])
        if name == 'wing_forces':
            for r in out.summary['wings']:
                paper = (f" (paper {r['paper_added_mass_peak_N']:g})" if r['paper_added_mass_peak_N'] is not None else '')
                print(f"  {r['case']:>22} {r['wing']:>8}: peak |F| translational {r['translational_peak_N']:.4f}, "
                      f"rotational {r['rotational_peak_N']:.4f}, added mass {r['added_mass_peak_N']:.4f} N{paper}; "
                      f"at stopper {100 * r['stopper_fraction']:4.1f} % (paper > {100 * r['paper_stopper_fraction_min']:g} %)")
        if name == 'induced_delay':
            print(induced_delay.format_table(out.summary['table'], out.summary['fit'],
                                             ctx.params['induced_delay']['paper_delay_exponent']))
        if name == 'passive_rotation':
            for r in out.summary['pitch']:
                paper = (f" (paper {r['paper_pitch_max_rad']:+.3f} / {r['paper_pitch_min_rad']:+.3f})"
                         if r['paper_pitch_max_rad'] is not None else '')
                print(f"  {r['case']:>22} {r['wing']:>8}: pitch max/min {r['pitch_max_rad']:+.3f} / "
                      f"{r['pitch_min_rad']:+.3f} rad{paper}, at stopper {100 * r['stopper_fraction']:4.1f} %, "
                      f"lag {r['pitch_lag_deg']:6.1f} deg ({1e3 * r['pitch_lag_s']:.2f} ms)")
    return 0
