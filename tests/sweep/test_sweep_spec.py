"""Sweep specs: parsing, clear errors, run enumeration and deterministic per-run seeds."""
from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from flap_msgs_py.config import ConfigError
from flap_tools.sweep.spec import load_spec, spec_from_dict

BASE = {'robot': 'xwing', 'duration_s': 2.0, 'wind': {'speed_m_s': 0.0, 'direction_rad': 0.0},
        'start': {'z_m': 1.5}}


def raw(**over):
    r = {'seed': 11, 'base': {'scenario': 'inline', 'override': {'duration_s': 0.5}},
         'parameters': {'gains.k_R': {'values': [1.0, 2.0, 3.0]},
                        'gains.k_Omega': {'linspace': {'start': 0.1, 'stop': 0.3, 'num': 2}}},
         'metrics': ['psi_max', 'psi_rms']}
    r.update(over)
    return r


def make(r, base=None):
    return spec_from_dict(r, '<test>', base_scenario=copy.deepcopy(base or BASE))


def test_grid_enumerates_the_product_in_row_major_order():
    s = make(raw())
    assert s.n_points == 6 and s.n_runs == 6
    pts = [s.run(i).params for i in range(6)]
    assert pts[0] == {'gains.k_R': 1.0, 'gains.k_Omega': 0.1}
    assert pts[1] == {'gains.k_R': 1.0, 'gains.k_Omega': 0.3}
    assert pts[5] == {'gains.k_R': 3.0, 'gains.k_Omega': 0.3}
    sc = s.run(3).scenario
    assert sc['gains'] == {'k_R': 2.0, 'k_Omega': 0.3}
    assert sc['duration_s'] == 0.5  # base override applied to every run
    assert sc['wind'] == BASE['wind'] and sc['seed'] == s.run(3).seed
    assert BASE.get('control') is None  # the base scenario is never modified


def test_zip_and_draws():
    s = make(raw(design='zip', draws=4, parameters={
        'a.x': {'values': [1, 2, 3]}, 'a.y': {'values': ['p', 'q', 'r']},
        'wind.speed_m_s': {'distribution': 'uniform', 'low': 0.5, 'high': 1.5}}))
    assert s.n_points == 3 and s.n_runs == 12
    r = s.run(9)  # point 2, draw 1
    assert r.params['a.x'] == 3 and r.params['a.y'] == 'r'
    speeds = [s.run(i).params['wind.speed_m_s'] for i in range(12)]
    assert all(0.5 <= v <= 1.5 for v in speeds) and len(set(speeds)) == 12


def test_random_distributions_in_bounds_and_choice_probabilities():
    s = make(raw(draws=400, parameters={
        'mass.scale': {'distribution': 'normal', 'mean': 1.0, 'std': 0.2, 'low': 0.9, 'high': 1.1},
        'wind.direction_rad': {'distribution': 'uniform', 'low': 0.0, 'high': 6.283185307179586},
        'k': {'distribution': 'loguniform', 'low': 0.01, 'high': 10.0},
        'attitude_controller': {'distribution': 'choice', 'values': ['tau1', 'tau3'], 'p': [0.0, 1.0]}}))
    rs = s.runs()
    m = [r.params['mass.scale'] for r in rs]
    assert min(m) == 0.9 and max(m) == 1.1  # clipped at the bounds, std 0.2 reaches them
    assert all(0.01 <= r.params['k'] <= 10.0 for r in rs)
    assert {r.params['attitude_controller'] for r in rs} == {'tau3'}
    assert rs[0].scenario['mass'] == {'scale': rs[0].params['mass.scale']}


def test_seeds_depend_on_sweep_seed_and_index_only():
    s1, s2 = make(raw(draws=5)), make(raw(draws=5))
    a = [s1.run(i) for i in range(s1.n_runs)]
    b = [s2.run(i) for i in reversed(range(s2.n_runs))][::-1]  # other order, other object
    assert [r.seed for r in a] == [r.seed for r in b]
    assert [r.params for r in a] == [r.params for r in b]
    assert len({r.seed for r in a}) == len(a)  # independent streams per run
    other = make(raw(draws=5, seed=12))
    assert [r.seed for r in a] != [other.run(i).seed for i in range(other.n_runs)]
    # A random draw of run i does not depend on how many runs the sweep has.
    big = make(raw(draws=5, parameters={**raw()['parameters'], 'w': {'distribution': 'uniform', 'low': 0, 'high': 1}}))
    small = make(raw(draws=2, parameters={**raw()['parameters'], 'w': {'distribution': 'uniform', 'low': 0, 'high': 1}}))
    assert big.run(1).params['w'] == small.run(1).params['w'] and big.run(1).seed == small.run(1).seed


@pytest.mark.parametrize('mutate, key, fix', [
    (lambda r: r.update(parmeters=r.pop('parameters')), 'sweep.parmeters', 'spelling'),
    (lambda r: r.pop('seed'), 'sweep.seed', 'add seed'),
    (lambda r: r['parameters'].update(w={'distribution': 'uniform', 'low': 1.0}), 'sweep.parameters.w.high', 'add high'),
    (lambda r: r['parameters'].update(w={'distribution': 'uniform', 'low': 2.0, 'high': 1.0}), 'sweep.parameters.w', 'swap'),
    (lambda r: r['parameters'].update(w={'distribution': 'gamma'}), 'sweep.parameters.w.distribution', 'one of'),
    (lambda r: r['parameters'].update(w={'values': [1, 'a']}), 'sweep.parameters.w.values', 'all numbers'),
    (lambda r: r['parameters'].update(w={'values': [1, 2], 'distribution': 'normal', 'mean': 0, 'std': 1}),
     'sweep.parameters.w', 'exactly one'),
    (lambda r: r['parameters'].update(w=3.0), 'sweep.parameters.w', 'values'),
    (lambda r: r.update(metrics=['psi_max', 'seed']), 'seed', 'reserved'),
    (lambda r: r.update(objective={'metric': 'pos_err_rms'}), 'sweep.objective.metric', 'add it'),
    (lambda r: r.update(design='zip'), 'sweep.design', 'equal'),
    (lambda r: r['parameters'].update({'duration_s.x': {'values': [1.0]}}), 'sweep.parameters.duration_s.x', 'not a section'),
    (lambda r: r['parameters'].update(w={'distribution': 'choice', 'values': ['a', 'b'], 'p': [0.5]}),
     'sweep.parameters.w.p', 'one probability'),
    (lambda r: r.update(draws=0), 'sweep.draws', 'between'),
])
def test_bad_specs_name_the_key_and_the_fix(mutate, key, fix):
    r = copy.deepcopy(raw())
    mutate(r)
    with pytest.raises(ConfigError) as e:
        make(r)
    msg = str(e.value)
    assert repr(key) in msg or key in msg, msg
    assert 'Fix:' in msg and fix in msg, msg


def test_spec_file_errors(tmp_path):
    p = tmp_path / 's.yaml'
    p.write_text('sweep:\n  seed: 1\n  base: {scenario: no_such_scenario_xyz}\n  parameters: {a: {values: [1]}}\n'
                 '  metrics: [psi_max]\n')
    with pytest.raises(ConfigError, match=r"sweep.base.scenario.*not found.*Fix"):
        load_spec(p)
    p.write_text('notsweep: {}\n')
    with pytest.raises(ConfigError, match=r"'sweep'.*Fix"):
        load_spec(p)
    sc = tmp_path / 'mine.yaml'
    scenario = {'name': 'mine', 'duration': 2.0, 'task': 'a', 'attitude_controller': 'tau1'}
    sc.write_text(yaml.safe_dump({'scenario': scenario}))
    good = raw(base={'scenario': str(sc)}, parameters={
        'start.position[2]': {'values': [1.0, 2.0]}, 'control.attitude_node.k_R': {'values': [1.0, 3.0]}})
    p.write_text(yaml.safe_dump({'sweep': good}))
    s = load_spec(p)
    assert s.name == 's' and all(s.base_scenario[k] == v for k, v in scenario.items())  # its scenario: section
    r = s.run(3)
    assert r.control == {'attitude_node': {'k_R': 3.0}} and 'control' not in r.scenario
    assert r.scenario['start']['position'][2] == 2.0
    with pytest.raises(ConfigError, match='out of range.*Fix'):
        s.run(s.n_runs)
    # Keys the scenario's or the controller's schema does not know fail when the spec is loaded.
    bad = copy.deepcopy(good)
    bad['parameters']['wind.speed_m_s'] = {'values': [0.5]}
    p.write_text(yaml.safe_dump({'sweep': bad}))
    with pytest.raises(ConfigError, match=r"wind.speed_m_s.*unknown key.*Fix"):
        load_spec(p)
    bad = copy.deepcopy(good)
    bad['parameters']['control.attitude_node.k_RR'] = {'values': [0.5]}
    p.write_text(yaml.safe_dump({'sweep': bad}))
    with pytest.raises(ConfigError, match=r"k_RR.*Fix"):
        load_spec(p)


@pytest.mark.parametrize('where, path, said', [
    ('parameters', 'control.atitude_node.k_R', "'atitude_node' is not a control node (config/control.yaml). "
                                               "Fix: did you mean 'attitude_node'?"),
    ('parameters', 'control.attitude_node.k_Rr', "'k_Rr' is not a parameter of attitude_node (config/control.yaml). "
                                                 "Fix: did you mean 'k_R'?"),
    ('override', 'control.eso_nod.omega_o', "'eso_nod' is not a control node"),
    ('parameters', 'control.attitude_node', 'a control path is control.<node>.<param>'),
])
def test_misspelt_control_paths_are_refused_naming_file_key_and_the_near_name(tmp_path, where, path, said):
    sc = tmp_path / 'mine.yaml'
    sc.write_text(yaml.safe_dump({'scenario': {'name': 'mine', 'duration': 2.0, 'task': 'a'}}))
    spec = raw(base={'scenario': str(sc)}, parameters={'start.position[2]': {'values': [1.0, 2.0]}})
    if where == 'override':
        spec['base']['override'] = {path: 1.0}
    else:
        spec['parameters'][path] = {'values': [1.0, 3.0]}
    p = tmp_path / 's.yaml'
    p.write_text(yaml.safe_dump({'sweep': spec}))
    with pytest.raises(ConfigError) as e:
        load_spec(p)
    msg = str(e.value)
    key = f"sweep.{'base.override' if where == 'override' else 'parameters'}.{path}"
    assert msg.startswith(f"{p}: key '{key}': ") and said in msg and '\n' not in msg, msg


def test_digest_changes_with_the_spec_or_scenario():
    a = make(raw())
    assert a.digest == make(raw()).digest
    assert a.digest != make(raw(seed=12)).digest
    assert a.digest != make(raw(), base={**BASE, 'duration_s': 3.0}).digest


SHIPPED = sorted((Path(__file__).resolve().parents[2] / 'config' / 'sweeps').glob('*.yaml'))


@pytest.mark.parametrize('path', SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_specs_parse(path):
    from flap_tools.sweep.paths import get_path

    s = load_spec(path)
    assert s.n_runs >= 2
    r = s.run(s.n_runs - 1)
    trees = {'control': r.control, 'robot_model': r.robot_model}
    for p in s.parameters:
        if not p.to_scenario:
            continue
        ns, _, rest = p.path.partition('.')
        tree, key = (trees[ns], rest) if ns in trees else (r.scenario, p.path)
        assert get_path(tree, key) == r.params[p.path]
    for path_, _ in s.derived:
        ns, _, rest = path_.partition('.')
        tree, key = (trees[ns], rest) if ns in trees else (r.scenario, path_)
        assert get_path(tree, key) is not None, path_


def test_variables_and_derived_scenario_keys():
    s = make(raw(draws=3, parameters={
        'wind_speed_m_s': {'distribution': 'uniform', 'low': 0.5, 'high': 1.0, 'to_scenario': False},
        'wind.dir_rad': {'values': [0.0, 1.5707963267948966], 'to_scenario': False},
        'start.z_m': {'values': [1.0]}},
        derived={'wind.constant': '[wind_speed_m_s * cos(wind_dir_rad), wind_speed_m_s * sin(wind_dir_rad), 0.0]',
                 'extra.half_z': 'start_z_m / 2'}))
    r = s.run(4)  # point 1 (dir pi/2), draw 1
    v = r.params['wind_speed_m_s']
    assert r.scenario['wind']['constant'] == pytest.approx([0.0, v, 0.0], abs=1e-12)
    assert 'wind_speed_m_s' not in r.scenario and 'dir_rad' not in r.scenario['wind']
    assert r.scenario['extra']['half_z'] == 0.5
    assert set(r.params) == {'wind_speed_m_s', 'wind.dir_rad', 'start.z_m'}  # variables are columns too


def test_list_items_by_index():
    base = {**BASE, 'wind': {'constant': [0.0, 0.0, 0.0]}}
    s = make(raw(parameters={'wind.constant[1]': {'values': [0.3, 0.6]}}), base=base)
    assert s.run(1).scenario['wind']['constant'] == [0.0, 0.6, 0.0]
    with pytest.raises(ConfigError, match=r"wind.constant\[5\]'.*list of 3.*Fix"):
        make(raw(parameters={'wind.constant[5]': {'values': [0.3]}}), base=base)


@pytest.mark.parametrize('expr, msg', [
    ('__import__("os")', 'not allowed'), ('a.real', 'not allowed'), ('nope * 2', "unknown name 'nope'"),
    ('[1, 2', 'not a valid expression'), ('log(-1.0 * x)', 'cannot evaluate'),
    ('9 ** 9 ** 9', 'exponent 3.8742e+08 is beyond the limit of 64'),
    ('[0.0] * 10 ** 8', 'a list of 1e+08 items is beyond the limit of 10000'),
    ('10 ** 60 * 10 ** 60 * 10 ** 60 * 10 ** 60 * 10 ** 60 * 10 ** 60', 'beyond 1e+300 in magnitude'),
    ('x * [0.0]', 'not a whole number'), ('-' * 100000 + '1', 'not a valid expression'),
])
def test_derived_expressions_are_safe_and_checked(expr, msg):
    with pytest.raises(ConfigError) as e:
        make(raw(parameters={'x': {'values': [1.0]}}, derived={'wind.constant': expr}))
    assert msg in str(e.value) and "'sweep.derived.wind.constant'" in str(e.value) and 'Fix:' in str(e.value)
