"""config/graphs/flight.yaml loads and resolves with the launcher: bridge_node with the given port
and protocol, the closed loop's control nodes with the same parameters, no simulator, wall time."""
from __future__ import annotations

import pytest

from flap_msgs_py.launcher import add_recorder, find_executable, load_graph, node_command, parse_arg_overrides


@pytest.mark.parametrize('layout', ['composed', 'per_node'])
def test_flight_graph_loads_and_resolves(tmp_path, layout):
    """The real-robot graph runs the same control nodes, with the same parameters, as the simulated
    closed loop, in both layouts (composed: the default of both)."""
    g = load_graph('flight', parse_arg_overrides(['port:=/dev/ttyACM0', 'protocol:=sbus', f'layout:={layout}']))
    closed = load_graph('closed_loop', {'task': 'hover', 'layout': layout})
    names = [n.name for n in g.nodes]
    assert 'sim_node' not in names and names[0] == 'bridge_node'
    assert names[1:] == [n.name for n in closed.nodes if n.name != 'sim_node']
    for n in g.nodes[1:]:
        assert n.parameters == closed.node(n.name).parameters and n.executable == closed.node(n.name).executable
    bridge = g.node('bridge_node')
    assert bridge.parameters[0]['port'] == '/dev/ttyACM0' and bridge.parameters[0]['protocol'] == 'sbus'
    assert bridge.stop_last and not any(n.use_sim_time for n in g.nodes)
    add_recorder(g, tmp_path / 'rec')
    for n in g.nodes:
        exe = find_executable(n.package, n.executable)
        assert exe.exists(), (n.package, n.executable)
        cmd = node_command(n, [], exe)
        assert 'use_sim_time:=true' not in ' '.join(cmd)
