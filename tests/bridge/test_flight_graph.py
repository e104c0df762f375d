"""config/graphs/flight.yaml loads and resolves with the launcher: bridge_node with the given port
and protocol, the closed loop's control nodes with the same parameters, no simulator, wall time."""
from __future__ import annotations

from flap_msgs_py.launcher import add_recorder, find_executable, load_graph, node_command, parse_arg_overrides


def test_flight_graph_loads_and_resolves(tmp_path):
    g = load_graph('flight', parse_arg_overrides(['port:=/dev/ttyACM0', 'protocol:=sbus']))
    closed = load_graph('closed_loop', {'task': 'hover'})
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
