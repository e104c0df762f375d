"""From a RunData to the metrics dict of `analyze_bag` (numpy only)."""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from flap_msgs_py import contract as C

from flap_tools.analysis import metrics as M
from flap_tools.analysis.rates import topic_rates
from flap_tools.analysis.runlog import RunData, hold

WRENCH_CHANNELS = ('force_x', 'force_y', 'force_z', 'torque_x', 'torque_y', 'torque_z')


def state_series(run: RunData):
    """(name, Series) of the body state used for scoring: ground truth when the bag has it (simulator),
    else the measured pose (real flights, ROS graph without ground truth)."""
    if run.has('ground_truth'):
        return 'ground_truth', run.series['ground_truth']
    if run.has('pose'):
        return 'pose', run.series['pose']
    return None, None


def scored_span(run: RunData) -> tuple[list[float], str]:
    """([a, b] s, why): the longest airborne segment of an imported flight, else the whole log."""
    rep = run.import_report or {}
    segs = rep.get('airborne_segments_s') or []
    if segs:
        a, b = max(segs, key=lambda s: s[1] - s[0])
        return [float(a), float(b)], 'longest airborne segment (flap import: altitude and motor channel)'
    return [0.0, float(run.duration_s)], 'whole log'


def errors(run: RunData) -> dict:
    """Error signals at the state's sample times: {'t_s', 'psi', 'e_p', 'state'} (None where absent)."""
    name, st = state_series(run)
    out = {'state': name, 't_s': None, 'psi': None, 'e_p': None, 'R_d': None, 'p_d': None,
           'psi_identity': None}
    if st is None:
        return out
    t = st.t_s
    out['t_s'] = t
    if run.has('att_sp'):
        sp = run.series['att_sp']
        R_d, ok = hold(sp.t_s, sp['R_d'], t)
        ps = np.full(t.size, np.nan)
        ps[ok] = M.psi(st['R'][ok], R_d[ok])
        bad = (run.import_report or {}).get('invalid_rotation_times_s') or []
        if bad:   # the log's R was not a rotation there (mocap glitch): leave those samples out
            ps[np.isin(np.round(t * 1e6), np.round(np.asarray(bad) * 1e6))] = np.nan
        out['psi'], out['R_d'] = ps, np.where(ok[:, None, None], R_d, np.nan)
        out['psi_identity'] = M.psi(st['R'], np.broadcast_to(np.eye(3), st['R'].shape))
    if run.has('pos_sp'):
        sp = run.series['pos_sp']
        p_d, ok = hold(sp.t_s, sp['p_d'], t)
        ep = np.full(t.size, np.nan)
        ep[ok] = M.position_error(st['p'][ok], p_d[ok])
        out['e_p'], out['p_d'] = ep, np.where(ok[:, None], p_d, np.nan)
    return out


def task_kind(run: RunData) -> str | None:
    """'attitude' (attitude setpoints only, or an imported attitude-hold flight), 'position', or None."""
    rep = run.import_report or {}
    if rep.get('task') == 'attitude_hold' and run.has('att_sp'):
        return 'attitude'
    if run.has('pos_sp'):
        return 'position'
    if run.has('att_sp'):
        return 'attitude'
    return None


def choose_window(run: RunData, err: dict, window: Sequence[float] | None, settings=None) -> M.Window:
    """The steady-state window: the one given (s from the first message), else the automatic one."""
    span, span_why = scored_span(run)
    if window is not None:
        t0, t1 = float(window[0]), float(window[1])
        if not t1 > t0:
            raise ValueError(f'window [{t0}, {t1}] s: the end must be after the start (--window T0,T1)')
        return M.Window(t0, t1, 'given by the user', None)
    kind = task_kind(run)
    e = err['psi'] if kind == 'attitude' else err['e_p']
    if e is None or err['t_s'] is None or not np.any(np.isfinite(e)):
        return M.Window(span[0], span[1], f'no error signal: {span_why}', None)
    ok = np.isfinite(e)
    w = M.steady_state_window(err['t_s'][ok], e[ok], span=span, settings=settings)
    what = 'Psi' if kind == 'attitude' else 'position error norm(p_d - p)'
    return M.Window(w.start_s, w.end_s, f'{w.rule}; error = {what}; span = {span_why}', w.settle_s)


def segment_metrics(run: RunData, err: dict, seg) -> dict:
    """Metrics of one airborne segment [a, b] s with its own automatic window."""
    from flap_tools.analysis.settings import steady_state_settings
    kind = task_kind(run)
    e = err['psi'] if kind == 'attitude' else err['e_p']
    ok = np.isfinite(e)
    w = M.steady_state_window(err['t_s'][ok], e[ok], span=seg, settings=steady_state_settings())
    out = {'span_s': [float(seg[0]), float(seg[1])], 'window_s': w.as_list()}
    out['psi_max'], out['psi_rms'] = M.max_rms(err['psi'], err['t_s'], w.as_list())
    out['pos_err_max'], out['pos_err_rms'] = M.max_rms(err['e_p'], err['t_s'], w.as_list())
    return out


def command_limits(run: RunData, robot=None) -> dict:
    """{joint: (low, high)} of the actuator commands.

    Real flights: the import report's limits (the PWM limits through the inverse channel map). Otherwise
    the controllers' own limits: each allocation output's +-limit (the robot config's allocation,
    flap_control.allocation; X-wing: wing biases and rudder), flap_frequency the robot's band (robot
    config, flap_control.robot_params).
    {} where a config cannot be read.
    """
    rep = run.import_report or {}
    if rep.get('command_limits'):
        return {k: tuple(v) for k, v in rep['command_limits'].items()}
    out = {}
    try:
        from flap_control.allocation import load_allocation
        for o in load_allocation(robot).outputs:
            out[o.name] = (-o.limit, o.limit)
    except Exception:   # noqa: BLE001 - limits only feed the saturation statistic
        pass
    try:
        from flap_control.robot_params import load_robot_params
        rp = load_robot_params(robot)
        out[C.JOINT_FLAP_FREQUENCY] = (rp.f_min_hz, rp.f_max_hz)
    except Exception:   # noqa: BLE001
        pass
    return out


def stroke_frequency(run: RunData, robot=None):
    """(t_s, f_hz, source) of the flapping frequency that sets the stroke phase: the logged
    flap_frequency command, else (open-loop runs) the robot's f_hover held from t = 0; (None, None,
    why) when neither exists."""
    f = run.commands.get(C.JOINT_FLAP_FREQUENCY)
    if f is not None and len(f):
        return f.t_s, f['value'], f'{C.ACTUATOR_COMMAND.name} {C.JOINT_FLAP_FREQUENCY}'
    try:
        from flap_control.robot_params import load_robot_params
        f0 = load_robot_params(robot).f_hover_hz
    except Exception:   # noqa: BLE001
        return None, None, f'no {C.JOINT_FLAP_FREQUENCY} command and no robot config: stroke phase unknown'
    return np.array([0.0]), np.array([f0]), f'no {C.JOINT_FLAP_FREQUENCY} command: the robot\'s f_hover {f0:g} Hz'


def _clean(x):
    """JSON-ready: numpy scalars/arrays -> floats/lists, NaN -> None."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    return x


def summarize(run: RunData, window: Sequence[float] | None = None, config=None) -> dict:
    """The metrics dict of `analyze_bag` (see there)."""
    from flap_tools.analysis.settings import analysis_config, steady_state_settings
    cfg = analysis_config(config)
    err = errors(run)
    win = choose_window(run, err, window, steady_state_settings(config))
    span, span_why = scored_span(run)
    out = {'source': str(run.path), 'duration_s': run.duration_s, 'truncated': run.truncated, 'task': task_kind(run),
           'state_source': err['state'], 'span_s': span, 'span_rule': span_why,
           'window_s': win.as_list(), 'window_rule': win.rule,
           'psi_max': None, 'psi_rms': None, 'pos_err_max': None, 'pos_err_rms': None}
    if err['psi'] is not None:
        out['psi_max'], out['psi_rms'] = M.max_rms(err['psi'], err['t_s'], win.as_list())
    if err['e_p'] is not None:
        out['pos_err_max'], out['pos_err_rms'] = M.max_rms(err['e_p'], err['t_s'], win.as_list())
    rep = run.import_report or {}
    if rep:
        out['airborne_segments_s'] = rep.get('airborne_segments_s')
        out['invalid_rotation_samples_excluded'] = len(rep.get('invalid_rotation_times_s') or [])
        if err['psi_identity'] is not None and rep.get('task') == 'attitude_hold':
            # the flights hold the identity attitude: Psi(R, I) beside Psi(R, R_d of the log)
            pi = err['psi_identity'].copy()
            pi[~np.isfinite(err['psi'])] = np.nan
            out['psi_identity_max'], out['psi_identity_rms'] = M.max_rms(pi, err['t_s'], win.as_list())
        out['segments'] = [segment_metrics(run, err, s) for s in rep.get('airborne_segments_s') or []]
        out['import'] = {k: rep[k] for k in ('source_file', 'samples', 'invalid_rotations', 'controller')
                         if k in rep}
    out['run'] = dict(run.run_metadata)
    out['rates'] = topic_rates(run, cfg['rates'])
    lim = command_limits(run)
    vals = {}
    for j, s in run.commands.items():
        m = (s.t_s >= win.start_s) & (s.t_s <= win.end_s)
        vals[j] = s['value'][m]
    out['saturation'] = M.saturation_fractions(vals, lim, cfg['saturation']['tolerance_fraction'])
    out['command_limits'] = {k: list(v) for k, v in lim.items()}
    out['upsilon'] = None
    out['cycle_average'] = None
    if run.has('wrench'):
        w = run.series['wrench']
        m = (w.t_s >= win.start_s) & (w.t_s <= win.end_s)
        sig = np.hstack([w['force'], w['torque']])
        if m.sum() >= 2:
            out['upsilon'] = {ch: M.upsilon(sig[m, i], t_s=w.t_s[m]) for i, ch in enumerate(WRENCH_CHANNELS)}
        f_t, f_hz, f_src = stroke_frequency(run)
        if f_t is not None and m.sum() >= 2:
            ph = M.stroke_phase(w.t_s, f_t, f_hz)
            ca = M.cycle_average(w.t_s, sig, ph, win.as_list())
            if ca is not None:
                out['cycle_average'] = {'cycles': ca['cycles'], 'frequency_source': f_src,
                                        'mean': dict(zip(WRENCH_CHANNELS, ca['mean'])),
                                        'std_of_cycle_means': dict(zip(WRENCH_CHANNELS, ca['std_of_cycle_means']))}
    return _clean(out)
