"""`flap analyze` tells the truth about a run: rates and missing messages on sample times against the
configured rates (embedded and real DDS bags), exactly the messages taken out of a bag reported
missing, run metadata in every bag read back by independent readers, and plots a person can read."""
from __future__ import annotations

import numpy as np
import pytest
import yaml

from flap_msgs_py import contract as C

DURATION_S = 2.0


def _scenario() -> dict:
    from flap_tools.bench.control import BenchRun
    sc = BenchRun('v_circle', 'position', 'tau3', 'u_t1', duration_s=DURATION_S).scenario()
    sc['name'] = 'truth_v_circle'
    sc['publish'] = {}                                      # the simulator's full topic set
    sc['ground'] = {'enabled': False, 'end_on_contact': False}
    return sc


@pytest.fixture(scope='module')
def embedded_bag(tmp_path_factory):
    from flap_tools.runner import run_scenario
    out = tmp_path_factory.mktemp('emb') / 'embedded'
    res = run_scenario(_scenario(), out_dir=out)
    assert res.success, res.end_detail
    return out


@pytest.fixture(scope='module')
def dds_bag(tmp_path_factory):
    """A short closed-loop lockstep run over DDS through `flap launch` (rosgraph.run_graph)."""
    from flap_tools.rosgraph import run_graph
    out = tmp_path_factory.mktemp('dds') / 'dds'
    res = run_graph(_scenario(), out, task='v_circle', attitude_controller='tau3', trajectory_controller='u_t1',
                    pacing='lockstep', timeout_s=240)
    assert res['exit_code'] == 0, res['output'][-3000:]
    return out


def _periodic(m):
    return {t: r for t, r in m['rates'].items() if r['kind'] == 'periodic'}


def _assert_truthful_rates(m):
    periodic = _periodic(m)
    for topic in (C.CLOCK.name, C.POSE.name, C.IMU.name, C.IMU_FILTERED.name, C.ODOM.name, C.SETPOINT_POSITION.name,
                  C.ACTUATOR_COMMAND.name, C.AERO_WRENCH.name, C.AERO_ELEMENTS.name, C.GROUND_TRUTH.name):
        r = periodic[topic]
        assert r['expected_rate_hz'] is not None, (topic, r['expected_from'])
        assert r['rate_hz'] == pytest.approx(r['expected_rate_hz'], rel=0.05), (topic, r)
    for topic, r in periodic.items():
        assert r['missing'] == 0, (topic, r)
        assert r['duplicates'] == 0, (topic, r)
    assert m['rates'][C.SIM_STATUS.name]['kind'] == 'event'


def test_embedded_bag_has_no_missing_messages_and_the_configured_rates(embedded_bag):
    from flap_tools.analysis.metrics import analyze_bag
    m = analyze_bag(embedded_bag)
    _assert_truthful_rates(m)
    from flap_msgs_py.config import config_path, load_config
    from flap_sim.scenario import SIM_SCHEMA
    clock_hz = load_config(config_path('sim.yaml'), SIM_SCHEMA, section='sim')['publish']['clock']
    assert m['rates'][C.CLOCK.name]['expected_rate_hz'] == pytest.approx(clock_hz)
    assert m['run']['runner'] == 'flap run' and m['run']['task'] == 'v_circle'


def test_dds_bag_has_no_missing_messages_and_says_what_flew(dds_bag):
    from flap_tools.analysis.metrics import analyze_bag
    m = analyze_bag(dds_bag)
    _assert_truthful_rates(m)
    # the default (composed) layout publishes one merged actuator command per tick (per_node: the
    # attitude and the trajectory node one each, at one stamp, which are not duplicates either)
    cmd = m['rates'][C.ACTUATOR_COMMAND.name]
    assert cmd['count'] == cmd['stamps'] and cmd['duplicates'] == 0
    run = m['run']
    assert (run['runner'], run['graph'], run['task'], run['pacing']) == ('flap launch', 'closed_loop', 'v_circle',
                                                                         'lockstep')
    assert (run['attitude_controller'], run['trajectory_controller']) == ('tau3', 'u_t1')
    assert run['scenario']['name'] == 'truth_v_circle' and run['scenario']['pacing'] == 'lockstep'
    assert run['gain_sets']['attitude_node'] and run['versions']['flap_msgs_py']
    # the scenario file beside the bag says the pacing the graph flew
    beside = yaml.safe_load((dds_bag.parent / f'{dds_bag.name}_scenario.yaml').read_text())['scenario']
    assert beside['pacing'] == 'lockstep'


def test_messages_taken_out_are_reported_missing_exactly(embedded_bag, tmp_path):
    from flap_msgs_py.bag import BagWriter, open_bag

    from flap_tools.analysis.metrics import analyze_bag
    reader = open_bag(embedded_bag)
    drop = {C.POSE.name: {50, 51, 52, 120}, C.IMU.name: {700}, C.CLOCK.name: {100, 101}}
    seen: dict = {}
    out = tmp_path / 'holes'
    with BagWriter(out, run_metadata=reader.run_metadata()) as w:
        for topic, type_name, t_ns, data in reader.raw_messages():
            i = seen[topic] = seen.get(topic, -1) + 1
            if i not in drop.get(topic, ()):
                w.write_serialized(topic, type_name, data, t_ns)
    m = analyze_bag(out)
    got = {t: r['missing'] for t, r in _periodic(m).items() if r['missing']}
    assert got == {C.POSE.name: 4, C.IMU.name: 1, C.CLOCK.name: 2}
    assert m['rates'][C.POSE.name]['missing_gaps'] == 2


def test_run_metadata_reads_back_with_the_mcap_library_and_rosbags(embedded_bag):
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader

    from flap_msgs_py.run_metadata import RECORD_NAME
    mcap_file = next(embedded_bag.glob('*.mcap'))
    with mcap_file.open('rb') as f:
        records = {r.name: r.metadata for r in make_reader(f).iter_metadata()}
    rec = records[RECORD_NAME]
    sc = yaml.safe_load(rec['scenario'])
    assert sc == {**sc, 'name': 'truth_v_circle', 'duration': DURATION_S, 'task': 'v_circle'}
    assert (rec['task'], rec['attitude_controller'], rec['trajectory_controller'], rec['seed']) == (
        'v_circle', 'tau3', 'u_t1', str(sc['seed']))
    assert yaml.safe_load(rec['gain_sets'])['attitude_node']
    assert 'flap_tools' in yaml.safe_load(rec['versions'])
    with Reader(embedded_bag) as bag:
        custom = bag.storage.metadata.custom
    assert custom == {**custom, **rec}


def test_report_shows_what_flew_and_explains_psi(embedded_bag, tmp_path):
    from flap_tools.analysis.report import analyze_run, text_summary
    res = analyze_run(embedded_bag, tmp_path / 'an', plots=True)
    md = (tmp_path / 'an' / 'report.md').read_text()
    page = (tmp_path / 'an' / 'report.html').read_text()
    for text in ('What flew', 'v_circle', 'tau3', 'u_t1', 'xwing_sim', 'Psi(R, R_d) = 1/2 tr(G (I - R_d^T R))',
                 'missing messages (gaps &gt; 1.5 expected periods): none'.replace('&gt;', '>')):
        assert text in md, text
    assert 'Psi(R, R_d) = 1/2 tr(G (I - R_d^T R))' in page and 'What flew' in page
    assert 'missing messages (gaps &gt; 1.5 expected periods): none' in page
    summary = text_summary(res['metrics'])
    assert 'drops' not in summary and 'task                   v_circle' in summary
    # 10 Hz elements sample no whole stroke cycle of a ~15 Hz stroke: said, not drawn
    assert 'no whole stroke cycle' in res['skipped']['stroke_forces']


def test_plots_unwrap_yaw_and_draw_the_3d_path_to_scale():
    from flap_msgs_py.conversions import rot_from_euler_zyx

    from flap_tools.analysis import plots as P
    t = np.linspace(0.0, 10.0, 501)
    yaw = np.radians(150.0) + np.radians(10.0) * t           # 150 -> 250 deg: crosses +-180
    R = np.array([rot_from_euler_zyx(0.0, 0.0, y) for y in yaw])
    fig = P.plot_attitude(t, R, title='yaw ramp')
    y = fig.axes[2].get_lines()[0].get_ydata()
    assert np.max(np.abs(np.diff(y))) < 1.0
    assert y[-1] == pytest.approx(250.0, abs=1e-6)
    p = np.stack([2.0 * np.cos(t), 2.0 * np.sin(t), 1.5 + 0.01 * t], axis=1)   # 4 m wide, 0.1 m tall
    ax3 = P.plot_path(t, p, None, None, title='circle').axes[0]
    spans = [np.diff(lim)[0] for lim in (ax3.get_xlim3d(), ax3.get_ylim3d(), ax3.get_zlim3d())]
    assert spans == pytest.approx([4.0] * 3, rel=1e-3)          # z drawn to the same scale as x and y


def test_imported_flight_says_it_is_a_flight_log_and_is_not_held_to_simulator_rates(imported_tau3):
    from flap_tools.analysis.metrics import analyze_bag
    m = analyze_bag(imported_tau3)
    assert (m['run']['runner'], m['run']['source'], m['run']['attitude_controller']) == (
        'flap import', 'flight log', 'tau3')
    pose = m['rates'][C.POSE.name]
    assert pose['expected_rate_hz'] is None and pose['expected_from'].startswith('median stamp gap')
