"""One sweep run: scenario -> embedded runner -> bag -> metrics -> one results row.

`execute_run(run)` is the function the executors ship to their workers. It never raises: an
exception, a run the runner ended early (robot lost, diverged) or a non-finite metric becomes a row
with status 'failed' or 'diverged' and a one-line reason, so one bad run never stops a sweep.
"""
from __future__ import annotations

import copy
import math
import os
import shutil
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

from flap_tools.sweep.results import STATUS_DIVERGED, STATUS_FAILED, STATUS_OK
from flap_tools.sweep.paths import get_path
from flap_tools.sweep.spec import RunSpec

_ABSENT = object()



def _complete_reasons() -> tuple:
    """The simulator's end reasons that mean "ran the whole scenario"."""
    from flap_sim.simulator import SUCCESS_REASONS

    return tuple(SUCCESS_REASONS)


def make_controller(run: RunSpec, nominal_robot: str):
    """The run's ControlStack when its spec changes gains (control.*) or the robot (robot_model.*);
    None otherwise (the runner then builds the scenario's own). The controllers always get the nominal
    robot, so a robot_model change is a model error."""
    sc = run.scenario
    if not (run.control or run.robot_model):
        return None
    if not (sc.get('attitude_controller') or sc.get('trajectory_controller')):
        if run.control:
            raise ValueError('control.* parameters need a closed-loop scenario (attitude_controller or '
                             'trajectory_controller set)')
        return None
    from flap_control.stack import ControlStack

    return ControlStack.from_config(task=sc.get('task') or 'hover',
                                    attitude_controller=sc.get('attitude_controller') or None,
                                    trajectory_controller=sc.get('trajectory_controller') or None,
                                    robot=nominal_robot or None, overrides=copy.deepcopy(dict(run.control)))


def run_dir_name(index: int) -> str:
    return f'run_{index:05d}'


def _field(obj: Any, *names: str, default: Any = None) -> Any:
    for n in names:
        if isinstance(obj, dict) and n in obj:
            return obj[n]
        if hasattr(obj, n):
            return getattr(obj, n)
    return default


def base_row(run: RunSpec) -> dict:
    """The columns every row has before the run: index, seed, parameters."""
    row = {'index': run.index, 'seed': run.seed, 'status': STATUS_FAILED, 'reason': '', 'wall_s': math.nan,
           'sim_time_s': math.nan, 'end_reason': '', 'window_start_s': math.nan, 'window_end_s': math.nan,
           'bag': ''}
    row.update(run.params)
    for m in run.metrics:
        row[m] = math.nan
    return row


def execute_run(run: RunSpec) -> dict:
    """Run one scenario with the embedded runner and collect its metrics (see module docstring)."""
    t0 = time.perf_counter()
    row = base_row(run)
    keep = run.keep_bag_dir is not None
    out_dir = Path(run.keep_bag_dir) / run_dir_name(run.index) if keep else Path(tempfile.mkdtemp(prefix='flap_sweep_'))
    try:
        from flap_tools.runner import run_scenario
        from flap_tools.analysis.metrics import analyze_bag

        if keep and out_dir.exists():
            shutil.rmtree(out_dir)  # a re-run replaces the old bag, never mixes with it
        out_dir.mkdir(parents=True, exist_ok=True)
        scenario = copy.deepcopy(dict(run.scenario))
        nominal = scenario.get('robot') or 'default'
        if run.robot_model:
            from flap_tools.sweep.robot_model import write_changed_robot

            scenario['robot'] = str(write_changed_robot(nominal, run.robot_model, out_dir))
        controller = make_controller(run, nominal)
        result = run_scenario(scenario, out_dir=str(out_dir), seed=run.seed, controller=controller,
                              progress=False)
        end = str(_field(result, 'end_reason', 'reason', default='') or '')
        row['end_reason'] = end
        sim_t = _field(result, 'sim_time_s', 'sim_time', default=None)
        row['sim_time_s'] = float(sim_t) if sim_t is not None else math.nan
        bag = _field(result, 'bag_path', 'bag', 'path', default=None)
        if bag is None:
            raise RuntimeError(f'the runner returned no bag path ({result!r})')
        if keep:
            row['bag'] = str(bag)
        early = bool(end) and end not in _complete_reasons()
        detail = str(_field(result, 'end_detail', 'detail', default='') or '')
        why_early = f'ended early: {end}' + (f' ({detail})' if detail else '')
        try:
            metrics = analyze_bag(bag)
        except Exception as exc:  # noqa: BLE001 - a run cut short may leave too little to score
            if not early:
                raise
            row['status'], row['reason'] = STATUS_DIVERGED, f'{why_early}; no metrics: {type(exc).__name__}: {exc}'
            row['wall_s'] = time.perf_counter() - t0
            return row  # (the finally clause still removes a temporary folder)
        window = metrics.get('window_s')
        if isinstance(window, (list, tuple)) and len(window) == 2:
            row['window_start_s'], row['window_end_s'] = (float(w) if w is not None else math.nan for w in window)
        absent, not_applicable = [], []
        for m in run.metrics:
            v = get_path(metrics, m, default=_ABSENT)
            if v is _ABSENT:
                absent.append(m)
            elif v is None:
                not_applicable.append(m)  # e.g. pos_err_* of an attitude task
            elif isinstance(v, bool) or not isinstance(v, (int, float)):
                raise TypeError(f'metric {m!r} is not a number ({type(v).__name__}); pick a number of '
                                f'analyze_bag, e.g. psi_max or upsilon.torque_x')
            else:
                row[m] = float(v)
        if absent:
            raise KeyError(f'analyze_bag gave no {absent} (it gives {sorted(metrics)})')
        bad = [m for m in run.metrics if m not in not_applicable and not math.isfinite(row[m])]
        if early:
            row['status'], row['reason'] = STATUS_DIVERGED, why_early
        elif bad:
            row['status'], row['reason'] = STATUS_DIVERGED, f'non-finite metric(s): {", ".join(bad)}'
        else:
            row['status'] = STATUS_OK
            if not_applicable:
                row['reason'] = f'not applicable to this run: {", ".join(not_applicable)}'
    except Exception as exc:  # noqa: BLE001 - recorded as the run's reason, the sweep goes on
        tb = traceback.extract_tb(exc.__traceback__)
        where = f' at {os.path.basename(tb[-1].filename)}:{tb[-1].lineno}' if tb else ''
        msg = ' '.join(f'{type(exc).__name__}: {exc}'.split())
        row['status'], row['reason'] = STATUS_FAILED, (msg[:400] + where)
    finally:
        if not keep:
            shutil.rmtree(out_dir, ignore_errors=True)
    row['wall_s'] = time.perf_counter() - t0
    return row
