"""Graph files, node commands and launch files (no processes started here; see test_graph_ros.py)."""
from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest
import yaml

from flap_msgs_py import launcher
from flap_msgs_py.launch_graph import launch_node_kwargs
from flap_msgs_py.graph import GraphError, add_recorder, load_graph, parse_arg_overrides
from flap_msgs_py.launcher import find_executable, node_command

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / 'ros2_ws' / 'src'
PACKAGES = ('flap_msgs_py', 'flap_sim', 'flap_control', 'flap_bridge', 'flap_tools')


def console_scripts(pkg: str) -> set[str]:
    """Executables declared in a package's setup.py (parsed, not executed)."""
    tree = ast.parse((SRC / pkg / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for k, v in zip(node.keys, node.values):
                if isinstance(k, ast.Constant) and k.value == 'console_scripts':
                    return {ast.literal_eval(e).split('=')[0].strip() for e in v.elts}
    return set()


def write_graph(tmp_path, text, name='g.yaml'):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_record_test_graph_parses_with_args():
    g = load_graph('record_test')
    assert g.name == 'record_test'
    assert [n.name for n in g.nodes] == ['chatter', 'pose_talker']
    assert [n.end_of_run for n in g.nodes] == [False, True]
    assert g.nodes[0].parameters[0]['count'] == 40 and g.nodes[0].parameters[0]['rate_hz'] == 50.0
    g2 = load_graph('record_test', parse_arg_overrides(['count:=7', 'rate_hz:=5']))
    assert g2.nodes[1].parameters[0]['count'] == 7
    assert isinstance(g2.nodes[1].parameters[0]['rate_hz'], float)          # typed like its default (50.0)
    with pytest.raises(GraphError, match="'count': expected a number"):
        load_graph('record_test', {'count': 'many'})


def test_node_command_shape(tmp_path):
    pfile = write_graph(tmp_path, 'n1:\n  ros__parameters: {a: 1}\n', 'p.yaml')
    g = load_graph(write_graph(tmp_path, f"""
graph: {{use_sim_time: true, env: {{FOO: bar}}}}
nodes:
  - {{name: n1, package: flap_msgs_py, executable: talker, parameters: [{{count: 3}}, p.yaml],
     remaps: {{/chatter: /talk}}, env: {{BAZ: 1}}, args: [--x]}}
"""))
    n = g.nodes[0]
    assert n.use_sim_time and n.env == {'FOO': 'bar', 'BAZ': '1'} and n.parameters[1] == pfile.resolve()
    files = launcher.write_inline_params(n, tmp_path)
    assert yaml.safe_load(files[0].read_text()) == {'n1': {'ros__parameters': {'count': 3}}}
    cmd = node_command(n, files)
    exe = Path(cmd[0])
    assert exe == Path(sys.prefix) / 'lib' / 'flap_msgs_py' / 'talker'
    assert cmd[1:] == ['--x', '--ros-args', '-r', '__node:=n1', '--params-file', str(files[0]),
                       '--params-file', str(pfile.resolve()), '-r', '/chatter:=/talk', '-p', 'use_sim_time:=true']


@pytest.mark.parametrize('text, match', [
    ('nodes: [{executable: talker}]', r"nodes\[0\]\.package'.*missing"),
    ('nodes: [{package: a, executable: b, colour: red}]', r'colour'),
    ('nodes: [{package: a, executable: b}, {package: a, executable: b}]', r'used twice'),
    ('nodes: [{package: a, executable: b, parameters: [$(arg nope)]}]', r"unknown graph argument 'nope'"),
    ('nodes: [{package: a, executable: b, parameters: [missing.yaml]}]', r'parameter file .missing.yaml. not found'),
    ('nodes: [{package: a, executable: b, end_of_run: maybe}]', r'end_of_run.*true or false'),
    ('nodes: []', r'non-empty list'),
    ('graph: {name: x}', r"'nodes'.*missing"),
    ('nodes: [{package: a, executable: b, name: 9bad}]', r'not a valid ROS node name'),
])
def test_bad_graphs_name_file_key_and_fix(tmp_path, text, match):
    p = write_graph(tmp_path, text)
    with pytest.raises(GraphError, match=match) as err:
        load_graph(p)
    assert str(p) in str(err.value)


def test_parameter_file_must_have_the_node_block(tmp_path):
    write_graph(tmp_path, 'other:\n  ros__parameters: {a: 1}\n', 'p.yaml')
    with pytest.raises(GraphError, match=r'has no n: \{ros__parameters'):
        load_graph(write_graph(tmp_path, 'nodes: [{name: n, package: a, executable: b, parameters: [p.yaml]}]'))


def test_undeclared_command_line_argument(tmp_path):
    p = write_graph(tmp_path, 'graph: {args: {count: 1}}\nnodes: [{package: a, executable: b}]')
    with pytest.raises(GraphError, match="'rate' is not declared"):
        load_graph(p, {'rate': 3})


def test_missing_executable_names_paths_and_fix():
    with pytest.raises(GraphError, match=r'not found \(looked at .*lib/flap_msgs_py/nosuch.*Fix: run `make venv`'):
        find_executable('flap_msgs_py', 'nosuch')


def test_recorder_is_required_unless_the_graph_says_otherwise(tmp_path):
    g = load_graph(write_graph(tmp_path, """
nodes:
  - {name: rec, package: flap_msgs_py, executable: recorder_node}
  - {name: a, package: flap_msgs_py, executable: talker}
  - {name: b, package: flap_msgs_py, executable: talker, required: true}
"""))
    assert [n.required for n in g.nodes] == [True, False, True]
    g = load_graph(write_graph(tmp_path, 'nodes: [{package: flap_msgs_py, executable: recorder_node, required: false}]'))
    assert not g.nodes[0].required
    with pytest.raises(GraphError, match=r"nodes\[0\]\.required"):
        load_graph(write_graph(tmp_path, 'nodes: [{package: a, executable: b, required: sometimes}]'))


def test_recorder_added_first_and_stopped_last(tmp_path):
    g = load_graph('record_test')
    rec = add_recorder(g, tmp_path / 'bag')
    assert g.nodes[0] is rec and rec.stop_last and rec.required and rec.executable == 'recorder_node'
    assert [p['output_dir'] for p in rec.parameters] == [str(tmp_path / 'bag')]
    # the recorder is told what flew: the graph, its arguments and each node's inline parameters
    meta = yaml.safe_load(rec.parameters[0]['run_metadata'])
    assert (meta['runner'], meta['graph'], meta['graph_args']) == ('flap launch', 'record_test', g.args)
    assert meta['parameter_overrides']['chatter']['topic'] == '/chatter'
    # a graph that already has a recorder keeps it (one recorder), pointed at the folder
    again = add_recorder(g, tmp_path / 'other')
    assert again is rec and len(g.nodes) == 3 and rec.parameters[-1]['output_dir'] == str(tmp_path / 'other')


def test_dry_run_prints_every_command(tmp_path, capsys):
    assert launcher.main(['record_test', '--record', str(tmp_path / 'b'), '--dry-run']) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split(':')[0] for line in out] == ['recorder', 'chatter', 'pose_talker']
    assert 'lib/flap_msgs_py/recorder_node --ros-args -r __node:=recorder' in out[0]
    assert not (tmp_path / 'b').exists()


def test_existing_bag_is_never_overwritten(tmp_path, capsys):
    (tmp_path / 'b').mkdir()
    (tmp_path / 'b' / 'metadata.yaml').write_text('keep me')
    assert launcher.main(['record_test', '--record', str(tmp_path / 'b')]) == 2
    assert 'already there' in capsys.readouterr().err
    assert (tmp_path / 'b' / 'metadata.yaml').read_text() == 'keep me'


def test_console_scripts_exist_in_the_venv():
    """`make venv` puts every console script where `ros2 run` looks: <prefix>/lib/<pkg>/<exe>."""
    for pkg in PACKAGES:
        for exe in console_scripts(pkg):
            assert (Path(sys.prefix) / 'lib' / pkg / exe).is_file(), f'{pkg}/{exe} missing: rerun make venv'


def _launch_files():
    return sorted(SRC.glob('*/launch/*.launch.py'))


def test_launch_files_parse_and_name_only_declared_executables():
    files = _launch_files()
    assert any(f.name == 'record_test.launch.py' for f in files)
    for f in files:
        tree = ast.parse(f.read_text(), str(f))
        compile(tree, str(f), 'exec')
        funcs = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
        assert 'generate_launch_description' in funcs, f
        calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, 'id', '') ==
                 'generate_graph_launch_description']
        assert len(calls) == 1, f
        arg = ast.literal_eval(calls[0].args[0])
        if arg is None:
            continue                      # graph.launch.py: the graph is a launch argument
        graph = load_graph(arg)
        add_recorder(graph, '/tmp/unused')
        for node in graph.nodes:
            assert node.executable in console_scripts(node.package), \
                f'{f.name}: {node.package}/{node.executable} is not a console script of {node.package}'


def test_launch_node_kwargs_match_the_launcher(tmp_path):
    g = load_graph('record_test')
    add_recorder(g, tmp_path / 'bag')
    kw = launch_node_kwargs(g)
    assert [k['node']['name'] for k in kw] == [n.name for n in g.nodes]
    assert [k['end_of_run'] for k in kw] == [False, False, True]
    assert [k['required'] for k in kw] == [True, False, False]
    talker = kw[1]['node']
    assert talker['package'] == 'flap_msgs_py' and talker['executable'] == 'talker'
    assert talker['parameters'][0]['topic'] == '/chatter' and talker['parameters'][-1] == {'use_sim_time': False}


def test_missing_executable_fails_before_anything_starts(tmp_path, capsys):
    g = write_graph(tmp_path, 'nodes: [{package: flap_msgs_py, executable: talker}, {package: nopkg, executable: nope}]')
    assert launcher.main([str(g), '--no-record']) == 2
    err = capsys.readouterr()
    assert "executable 'nope' of package 'nopkg' not found" in err.err
    assert 'started' not in err.out


def test_closed_loop_layouts_select_their_nodes_with_when():
    """layout:=per_node starts each control node, layout:=composed (the default) the one control_node;
    the composed sim_node waits for one sensor subscriber (the control process), not three. The HIL
    graph has the same two layouts."""
    per_node = load_graph('closed_loop', {'layout': 'per_node'})
    composed = load_graph('closed_loop')
    hil, hil_per_node = load_graph('hil'), load_graph('hil', {'layout': 'per_node'})
    control = {'filter_node', 'eso_node', 'reference_node', 'trajectory_node', 'attitude_node'}
    assert 'control_node' in [n.name for n in hil.nodes] and not control & {n.name for n in hil.nodes}
    assert control <= {n.name for n in hil_per_node.nodes} and 'control_node' not in [n.name for n in hil_per_node.nodes]
    assert [n.name for n in per_node.nodes] == ['sim_node', 'filter_node', 'eso_node', 'reference_node',
                                                'trajectory_node', 'attitude_node']
    assert [n.name for n in composed.nodes] == ['sim_node', 'control_node']
    for g in (per_node, composed):
        assert all(n.executable in console_scripts(n.package) for n in g.nodes)
    def waits(g):        # the last parameter mapping naming wait_for wins
        return [p['wait_for'] for p in g.node('sim_node').parameters if isinstance(p, dict) and 'wait_for' in p][-1]
    assert '/flap/pose:3' in waits(per_node) and '/flap/pose:1' in waits(composed)
    ctl = composed.node('control_node').parameters[0]
    assert ctl['attitude_node']['controller'] == 'tau3' and ctl['reference_node']['task'] == 'v_circle'


def test_when_names_a_declared_argument(tmp_path):
    p = write_graph(tmp_path, 'graph: {args: {mode: a}}\nnodes:\n'
                              '  - {name: x, package: flap_msgs_py, executable: talker, when: {mode: a}}\n'
                              '  - {name: y, package: flap_msgs_py, executable: talker, when: {mode: b}}\n')
    assert [n.name for n in load_graph(p).nodes] == ['x']
    assert [n.name for n in load_graph(p, {'mode': 'b'}).nodes] == ['y']
    bad = write_graph(tmp_path, 'nodes:\n  - {name: x, package: flap_msgs_py, executable: talker, when: {nope: a}}\n',
                      'bad.yaml')
    with pytest.raises(GraphError, match="unknown graph argument 'nope'"):
        load_graph(bad)
