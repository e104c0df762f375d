"""Figures and the self-contained report of one run: report.md (PNG links) and report.html (PNGs
embedded as base64, opens anywhere), plus metrics.json."""
from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import numpy as np

from flap_msgs_py import contract as C
from flap_msgs_py.run_metadata import scenario_text, summary_rows

from flap_tools.analysis import metrics as M
from flap_tools.analysis import plots as P
from flap_tools.analysis.runlog import RunData, read_elements
from flap_tools.analysis.summary import WRENCH_CHANNELS, command_limits, errors, state_series, stroke_frequency

PLOT_TITLES = {
    'attitude': 'ZYX Euler angles and Psi',
    'path': '3D and top-view path against the desired',
    'commands': 'actuator commands',
    'wrench': 'aerodynamic wrench',
    'stroke_forces': 'four force components over one stroke cycle',
    'span_distribution': 'force distribution along the span',
}


def build_figures(run: RunData, result: dict) -> dict:
    """{name: Figure or str (why the plot is not applicable)} for every plot of PLOT_TITLES."""
    from flap_tools.analysis.settings import analysis_config
    cfg = analysis_config()
    win = result['window_s']
    figs: dict = {}
    err = errors(run)
    _, st = state_series(run)
    label = run.path.stem
    if st is not None:
        figs['attitude'] = P.plot_attitude(st.t_s, st['R'], err['R_d'], err['psi'], win, title=label)
        figs['path'] = P.plot_path(st.t_s, st['p'], err['p_d'], win, title=label)
    else:
        figs['attitude'] = figs['path'] = 'no pose or ground truth in the log'
    if run.commands:
        figs['commands'] = P.plot_commands(run.commands, command_limits(run), win, title=label)
    else:
        figs['commands'] = f'no {C.ACTUATOR_COMMAND.name} in the log'
    if run.has('wrench'):
        w = run.series['wrench']
        figs['wrench'] = P.plot_wrench(w.t_s, w['force'], w['torque'], win, title=label)
    else:
        figs['wrench'] = f'no {C.AERO_WRENCH.name} in the log (simulator only)'
    if C.AERO_ELEMENTS.name not in run.topics:
        figs['stroke_forces'] = figs['span_distribution'] = f'no {C.AERO_ELEMENTS.name} in the log (simulator only)'
        return figs
    f_t, f_hz, f_src = stroke_frequency(run)
    t_el = (run.times_ns[C.AERO_ELEMENTS.name] - run.t0_ns) / 1e9
    mid = 0.5 * (win[0] + win[1])
    cycle_span = None
    if f_t is not None:
        ph = M.stroke_phase(t_el, f_t, f_hz)
        cyc = whole_cycle_near(ph, t_el, mid)
        if cyc is not None:
            span = (float(t_el[cyc][0]), float(t_el[cyc][-1]))
            cycle_span = span
            clouds = read_elements(run.path, span_s=span, t0_ns=run.t0_ns)
            tt = np.array([c[0] for c in clouds])
            figs['stroke_forces'] = P.plot_stroke_forces(M.stroke_phase(tt, f_t, f_hz),
                                                         [c[1] for c in clouds], title=label)
        else:
            rate = (len(t_el) - 1) / (t_el[-1] - t_el[0]) if len(t_el) > 1 and t_el[-1] > t_el[0] else 0.0
            figs['stroke_forces'] = (f'{C.AERO_ELEMENTS.name} at {rate:.3g} Hz samples no whole stroke cycle '
                                     f'(flapping about {float(np.median(f_hz)):.3g} Hz); a scenario publishing '
                                     f'aero_elements at least 10 times the flapping frequency draws it')
    else:
        figs['stroke_forces'] = f_src
    fr = cfg['plots']['span_instants_fraction']
    if cycle_span is not None:     # instants at fractions of the stroke cycle plotted above
        instants = [cycle_span[0] + f * (cycle_span[1] - cycle_span[0]) for f in fr]
    else:                          # else at fractions of the window
        instants = [win[0] + f * (win[1] - win[0]) for f in fr]
    clouds = read_elements(run.path, times_s=instants, t0_ns=run.t0_ns)
    figs['span_distribution'] = (P.plot_span_distribution(clouds, surface_names(clouds), title=label) if clouds
                                 else 'no element messages near the chosen instants')
    return figs


def surface_names(clouds) -> dict | None:
    """{surface index: name} from the default robot description when its surface count matches the
    cloud's (the simulator numbers surfaces in the robot's order); None otherwise."""
    if not clouds:
        return None
    n = len(np.unique(P.element_surface(clouds[0][1])))
    try:
        from flap_sim.robot import load_robot
        names = [s.name for s in load_robot(None).surfaces]
    except Exception:   # noqa: BLE001 - labels only
        return None
    return dict(enumerate(names)) if len(names) == n else None


def whole_cycle_near(phase_cycles: np.ndarray, t_s: np.ndarray, at_s: float, min_samples: int = 3):
    """Mask of the samples of the stroke cycle nearest to at_s (s) that the samples cover whole
    (first sample in the first tenth of the cycle, last in the last tenth); None if there is none."""
    c = np.floor(phase_cycles)
    best, best_d = None, None
    for k in np.unique(c):
        m = c == k
        if m.sum() < min_samples:
            continue
        frac = phase_cycles[m] - k
        if frac.min() > 0.1 or frac.max() < 0.9:
            continue
        d = abs(float(np.mean(t_s[m])) - at_s)
        if best_d is None or d < best_d:
            best, best_d = m, d
    return best


def _fmt(v, digits=4):
    if v is None:
        return 'n/a'
    if isinstance(v, float):
        return f'{v:.{digits}g}'
    return str(v)


def metric_rows(result: dict) -> list[tuple[str, str]]:
    """(label, value) rows of the headline metrics."""
    rows = [('task kind (from the setpoint topics)', _fmt(result.get('task'))), ('state used', _fmt(result.get('state_source'))),
            ('steady-state window (s from first message)',
             f"[{result['window_s'][0]:.3f}, {result['window_s'][1]:.3f}]"),
            ('window rule', result['window_rule']),
            ('Psi MAX', _fmt(result['psi_max'])), ('Psi RMS', _fmt(result['psi_rms'])),
            ('position error MAX (m)', _fmt(result['pos_err_max'])),
            ('position error RMS (m)', _fmt(result['pos_err_rms']))]
    if 'psi_identity_max' in result:
        rows += [('Psi(R, I) MAX', _fmt(result['psi_identity_max'])),
                 ('Psi(R, I) RMS', _fmt(result['psi_identity_rms']))]
    if result.get('airborne_segments_s') is not None:
        rows.append(('airborne segments (s)', ', '.join(f'[{a:.2f}, {b:.2f}]' for a, b in result['airborne_segments_s'])))
        rows.append(('samples left out (logged R not a rotation)', _fmt(result.get('invalid_rotation_samples_excluded'))))
    rows.append(('duration (s)', _fmt(result['duration_s'])))
    if result.get('truncated'):
        rows.append(('bag', 'incomplete (writer killed or file cut): analysed up to its last complete chunk'))
    return rows


PSI_TEXT = ('Psi is the attitude error of docs/model.md section 4.2: Psi(R, R_d) = 1/2 tr(G (I - R_d^T R)) with G = I, '
            'i.e. 1 - cos(theta) for a rotation error of angle theta between the attitude R and the desired R_d '
            '(0 when they agree, 2 when upside down; Psi = 0.01 is about 8.1 deg, 0.1 about 25.8 deg). '
            'MAX and RMS are taken over the steady-state window.')


def periodic_rates(result: dict) -> list:
    return [(t, r) for t, r in (result.get('rates') or {}).items() if r.get('kind') == 'periodic']


def event_rates(result: dict) -> list:
    return [(t, r) for t, r in (result.get('rates') or {}).items() if r.get('kind') == 'event']


def _expected(r: dict) -> str:
    if r.get('expected_rate_hz') is None:
        return r.get('expected_from') or 'unknown'
    err = r.get('rate_error')
    return f"{_fmt(r['expected_rate_hz'])} Hz ({r.get('expected_from')}" + (
        f', {100 * err:+.1f} %)' if err is not None else ')')


def missing_line(result: dict) -> str:
    """One line: the messages missing inside each periodic topic (gaps over missing_factor periods)."""
    from flap_tools.analysis.settings import analysis_config
    f = analysis_config()['rates']['missing_factor']
    lost = [(t, r) for t, r in periodic_rates(result) if r['missing']]
    head = f'missing messages (gaps > {f:g} expected periods): '
    if not lost:
        return head + 'none'
    return head + ', '.join(f"{t} {r['missing']} in {r['missing_gaps']} gap{'s' if r['missing_gaps'] > 1 else ''}"
                            for t, r in lost)


def duplicate_line(result: dict) -> str:
    """'' or one line naming the topics with more messages per stamp than they have publishers."""
    dup = [(t, r) for t, r in periodic_rates(result) if r.get('duplicates')]
    if not dup:
        return ''
    return 'duplicate stamps (more messages at one stamp than the topic has publishers): ' + ', '.join(
        f"{t} {r['duplicates']}" for t, r in dup)


def _event_text(r: dict) -> str:
    lv = ', '.join(f'{k} {v}' for k, v in r['levels'].items())
    return (f"{r['count']} message{'s' if r['count'] != 1 else ''} (t {_fmt(r['first_s'])} .. {_fmt(r['last_s'])} s)"
            + (f'; statuses {lv}' if lv else ''))


def text_summary(result: dict) -> str:
    """Plain-text summary for the terminal."""
    lines = [f"run: {result['source']}"]
    w = max(len(k) for k, _ in metric_rows(result))
    lines += [f'  {k:<{w}}  {v}' for k, v in metric_rows(result)]
    if result.get('segments'):
        lines.append('  per airborne segment:')
        for s in result['segments']:
            lines.append(f"    span [{s['span_s'][0]:.2f}, {s['span_s'][1]:.2f}] window [{s['window_s'][0]:.2f}, "
                         f"{s['window_s'][1]:.2f}]: Psi MAX {_fmt(s['psi_max'])} RMS {_fmt(s['psi_rms'])}, "
                         f"|e_p| MAX {_fmt(s['pos_err_max'])} RMS {_fmt(s['pos_err_rms'])} m")
    run_rows = summary_rows(result.get('run') or {})
    lines.append('  what flew (run metadata):' if run_rows else '  what flew: no run metadata in the bag')
    lines += [f'    {k:<22} {v}' for k, v in run_rows]
    lines.append('  topic rates (on sample times: header stamps, /clock by its clock field):')
    for topic, r in periodic_rates(result):
        lines.append(f"    {topic:<34} n={r['count']:<7} {_fmt(r['rate_hz'])} Hz, expected {_expected(r)}  "
                     f"largest gap {_fmt(r['largest_gap_ms'])} ms")
    lines.append(f'  {missing_line(result)}')
    dup = duplicate_line(result)
    if dup:
        lines.append(f'  {dup}')
    ev = event_rates(result)
    if ev:
        lines.append('  events:')
        lines += [f'    {topic:<34} {_event_text(r)}' for topic, r in ev]
    if result['saturation']:
        lines.append('  command saturation (fraction of window samples at a limit):')
        for j, s in result['saturation'].items():
            lines.append(f"    {j:<16} low {s['low']:.3f} high {s['high']:.3f} total {s['total']:.3f} "
                         f"limits [{s['limits'][0]:.4g}, {s['limits'][1]:.4g}]")
    if result.get('upsilon'):
        lines.append('  upsilon of the aero wrench (sqrt(N s) / sqrt(N m s)): ' +
                     ', '.join(f'{k} {_fmt(v)}' for k, v in result['upsilon'].items()))
    if result.get('cycle_average'):
        ca = result['cycle_average']
        lines.append(f"  cycle-averaged wrench over {ca['cycles']} cycles (phase from {ca.get('frequency_source')}): " +
                     ', '.join(f'{k} {_fmt(v)}' for k, v in ca['mean'].items()))
    return '\n'.join(lines)


def _tables_md(result: dict) -> str:
    out = ['| metric | value |', '|---|---|']
    out += [f'| {k} | {v} |' for k, v in metric_rows(result)]
    if result.get('segments'):
        out += ['', '| airborne segment (s) | window (s) | Psi MAX | Psi RMS | e_p MAX (m) | e_p RMS (m) |',
                '|---|---|---|---|---|---|']
        out += [f"| [{s['span_s'][0]:.2f}, {s['span_s'][1]:.2f}] | [{s['window_s'][0]:.2f}, {s['window_s'][1]:.2f}] | "
                f"{_fmt(s['psi_max'])} | {_fmt(s['psi_rms'])} | {_fmt(s['pos_err_max'])} | {_fmt(s['pos_err_rms'])} |"
                for s in result['segments']]
    out += ['', '| topic | messages | rate (Hz) | expected (Hz) | expected from | largest gap (ms) | missing |',
            '|---|---|---|---|---|---|---|']
    out += [f"| {t} | {r['count']} | {_fmt(r['rate_hz'])} | {_fmt(r['expected_rate_hz'])} | {r.get('expected_from', '')} | "
            f"{_fmt(r['largest_gap_ms'])} | {r['missing']} |" for t, r in periodic_rates(result)]
    ev = event_rates(result)
    if ev:
        out += ['', '| event topic | messages | first (s) | last (s) | diagnostic levels |', '|---|---|---|---|---|']
        out += [f"| {t} | {r['count']} | {_fmt(r['first_s'])} | {_fmt(r['last_s'])} | "
                f"{', '.join(f'{k} {v}' for k, v in r['levels'].items()) or '-'} |" for t, r in ev]
    if result['saturation']:
        out += ['', '| command | at low limit | at high limit | limits |', '|---|---|---|---|']
        out += [f"| {j} | {s['low']:.3f} | {s['high']:.3f} | [{s['limits'][0]:.4g}, {s['limits'][1]:.4g}] |"
                for j, s in result['saturation'].items()]
    if result.get('upsilon'):
        ca = (result.get('cycle_average') or {}).get('mean', {})
        out += ['', '| wrench channel | upsilon | cycle average |', '|---|---|---|']
        out += [f"| {ch} | {_fmt(result['upsilon'].get(ch))} | {_fmt(ca.get(ch))} |" for ch in WRENCH_CHANNELS]
    return '\n'.join(out)


def _md_table(header: tuple, rows) -> str:
    return '\n'.join([f"| {' | '.join(header)} |", '|' + '---|' * len(header)] +
                     [f"| {' | '.join(str(c) for c in r)} |" for r in rows])


def report_blocks(result: dict, pngs: dict, skipped: dict) -> list[tuple]:
    """The report as blocks ('h2' | 'p' | 'table' | 'pre', text) and ('img', name, path), in order."""
    run = result.get('run') or {}
    rows = summary_rows(run)
    blocks: list[tuple] = [('h2', 'What flew')]
    if rows:
        blocks.append(('table', _md_table(('run metadata', 'value'), rows)))
        sc = scenario_text(run)
        if sc:
            blocks += [('p', 'Scenario as flown:'), ('pre', sc)]
    else:
        blocks.append(('p', 'The bag carries no run metadata (flap_run record / custom_data): what flew is unknown.'))
    blocks += [('h2', 'Metrics'), ('p', PSI_TEXT)]
    tables = _tables_md(result).split('\n\n')
    blocks += [('table', t) for t in tables if not t.startswith('| topic') and not t.startswith('| event topic')]
    blocks += [('h2', 'Topic rates'),
               ('p', 'Rates and gaps on each message\'s sample time (header stamp; /clock: its clock field), '
                     'against the rate the run was configured for.'),
               ('p', missing_line(result))]
    dup = duplicate_line(result)
    if dup:
        blocks.append(('p', dup))
    blocks += [('table', t) for t in tables if t.startswith('| topic') or t.startswith('| event topic')]
    for name, path in pngs.items():
        blocks += [('h2', PLOT_TITLES[name]), ('img', name, path)]
    if skipped:
        blocks += [('h2', 'Plots not made'), ('ul', [f'{PLOT_TITLES[k]}: {v}' for k, v in skipped.items()])]
    return blocks


def _html_table(block: str) -> str:
    rows = [r for r in block.strip().split('\n') if r and not r.startswith('|---')]
    cells = [[html.escape(c.strip()) for c in r.strip().strip('|').split(' | ')] for r in rows]
    return ('<table><tr>' + ''.join(f'<th>{c}</th>' for c in cells[0]) + '</tr>' +
            ''.join('<tr>' + ''.join(f'<td>{c}</td>' for c in r) + '</tr>' for r in cells[1:]) + '</table>')


def write_report(out_dir, result: dict, pngs: dict, skipped: dict) -> dict:
    """report.md + report.html in out_dir; returns {'markdown': path, 'html': path}."""
    out_dir = Path(out_dir)
    title = f"Run report: {Path(result['source']).stem}"
    blocks = report_blocks(result, pngs, skipped)
    md = [f'# {title}', '', f"Source: `{result['source']}`", '']
    body = [f'<h1>{html.escape(title)}</h1>', f"<p>Source: <code>{html.escape(result['source'])}</code></p>"]
    for kind, *rest in blocks:
        if kind == 'h2':
            md += [f'## {rest[0]}', '']
            body.append(f'<h2>{html.escape(rest[0])}</h2>')
        elif kind == 'p':
            md += [rest[0], '']
            body.append(f'<p>{html.escape(rest[0])}</p>')
        elif kind == 'pre':
            md += ['```yaml', rest[0], '```', '']
            body.append(f'<pre>{html.escape(rest[0])}</pre>')
        elif kind == 'table':
            md += [rest[0], '']
            body.append(_html_table(rest[0]))
        elif kind == 'ul':
            md += [f'- {x}' for x in rest[0]] + ['']
            body.append('<ul>' + ''.join(f'<li>{html.escape(x)}</li>' for x in rest[0]) + '</ul>')
        elif kind == 'img':
            name, path = rest
            md += [f'![{name}]({Path(path).name})', '']
            data = base64.b64encode(Path(path).read_bytes()).decode('ascii')
            body.append(f'<img alt="{name}" src="data:image/png;base64,{data}">')
    md_path = out_dir / 'report.md'
    md_path.write_text('\n'.join(md))
    style = ('body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse;margin:1em 0}'
             'td,th{border:1px solid #ccc;padding:2px 8px;font-size:90%}img{max-width:100%}'
             'pre{background:#f6f6f6;padding:6px;font-size:85%;max-height:24em;overflow:auto}')
    html_path = out_dir / 'report.html'
    html_path.write_text(f'<!doctype html><html><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
                         f'<style>{style}</style></head><body>{"".join(body)}</body></html>\n')
    return {'markdown': str(md_path), 'html': str(html_path)}


def analyze_run(path, out_dir=None, window=None, plots: bool = True, progress=None) -> dict:
    """Metrics, plots and report of one bag. Returns {'metrics', 'out_dir', 'pngs', 'skipped', 'report'}.
    progress: callable(str) told each stage as it starts (reading, metrics, each plot, report)."""
    from flap_tools.analysis.runlog import load_run
    from flap_tools.analysis.settings import analysis_config
    from flap_tools.analysis.summary import summarize
    say = progress or (lambda _text: None)
    say(f'reading {path}')
    run = load_run(path)
    say(f'metrics of {run.duration_s:.1f} s of log')
    result = summarize(run, window=window)
    out = Path(out_dir) if out_dir is not None else run.folder / 'analysis'
    out.mkdir(parents=True, exist_ok=True)
    (out / 'metrics.json').write_text(json.dumps(result, indent=2) + '\n')
    pngs, skipped, rep = {}, {}, None
    if plots:
        dpi = analysis_config()['plots']['dpi']
        say('building the figures')
        figs = build_figures(run, result)
        for i, (name, fig) in enumerate(figs.items(), 1):
            if isinstance(fig, str):
                skipped[name] = fig
            else:
                say(f'plot {i}/{len(figs)}: {name}')
                pngs[name] = str(P.save(fig, out / f'{name}.png', dpi=dpi))
        say(f'report in {out}')
        rep = write_report(out, result, pngs, skipped)
    return {'metrics': result, 'out_dir': str(out), 'pngs': pngs, 'skipped': skipped, 'report': rep}
