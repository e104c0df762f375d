"""Graph YAML -> `ros2 launch` description, for machines with a full ROS 2 install.

The launch/*.launch.py files are two lines each:

    from flap_msgs_py.launch_graph import generate_graph_launch_description
    def generate_launch_description():
        return generate_graph_launch_description('record_test')

so `ros2 launch flap_msgs_py record_test.launch.py count:=100 record_dir:=runs/x` starts the same
nodes, parameters, remaps, use_sim_time and environment as `flap launch record_test --record runs/x`.
Launch arguments: every graph argument (graph.args), `record` (true/false, default true) and
`record_dir` (bag folder; default runs/<graph>_<UTC time>). The run shuts down when the end-of-run
node exits or any node exits non-zero, as with `flap launch`.

`launch` and `launch_ros` are imported only inside generate_graph_launch_description (they are not on
PyPI); `launch_node_kwargs` is plain Python and is what the tests check.
"""
from __future__ import annotations

from datetime import datetime, timezone
from pathlib import Path

import yaml

from .graph import Graph, add_recorder, load_graph
from .launcher import launcher_settings


def launch_node_kwargs(graph: Graph) -> list[dict]:
    """For each node: {'node': kwargs of launch_ros.actions.Node, 'end_of_run': bool, 'required': bool}."""
    out = []
    for n in graph.nodes:
        params = [str(p) if isinstance(p, Path) else dict(p) for p in n.parameters]
        params.append({'use_sim_time': bool(n.use_sim_time)})
        out.append({'node': {'package': n.package, 'executable': n.executable, 'name': n.name,
                             'parameters': params, 'remappings': list(n.remaps.items()),
                             'additional_env': dict(n.env), 'arguments': list(n.args), 'output': 'screen'},
                    'end_of_run': n.end_of_run, 'required': n.required})
    return out


def _default_record_dir(graph: Graph) -> Path:
    stamp = datetime.now(timezone.utc).strftime('%Y_%m_%d-%H_%M_%S')
    return (Path(launcher_settings()['output_dir']) / f'{graph.name}_{stamp}').resolve()


def graph_actions(graph: Graph) -> list:
    """launch actions (Node + exit handlers) of a parsed graph."""
    from launch.actions import RegisterEventHandler, Shutdown
    from launch.event_handlers import OnProcessExit
    from launch_ros.actions import Node

    actions = []
    for entry in launch_node_kwargs(graph):
        node = Node(**entry['node'])
        name, end_of_run, required = entry['node']['name'], entry['end_of_run'], entry['required']

        def on_exit(event, _context, name=name, end_of_run=end_of_run, required=required):
            if event.returncode != 0:
                return [Shutdown(reason=f'node {name!r} crashed (exit code {event.returncode})')]
            if end_of_run:
                return [Shutdown(reason=f'end of run: node {name!r} finished')]
            if required:
                return [Shutdown(reason=f'required node {name!r} ended (exit code 0) while the graph ran')]
            return None

        actions += [node, RegisterEventHandler(OnProcessExit(target_action=node, on_exit=on_exit))]
    return actions


def generate_graph_launch_description(graph_name: str | None = None):
    """LaunchDescription of a graph (by name in config/graphs/ or path); None: launch argument `graph`."""
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction

    declared = [DeclareLaunchArgument('record', default_value='true', description='add the recorder'),
                DeclareLaunchArgument('record_dir', default_value='', description='bag folder of the recorder')]
    if graph_name is None:
        declared.insert(0, DeclareLaunchArgument('graph', description='graph YAML (path or name in config/graphs/)'))
    else:
        for key, value in load_graph(graph_name).args.items():
            declared.append(DeclareLaunchArgument(key, default_value=str(value), description='graph argument'))

    def setup(context):
        cfg = context.launch_configurations
        name = graph_name or cfg['graph']
        defaults = load_graph(name).args
        graph = load_graph(name, {k: yaml.safe_load(cfg[k]) for k in defaults if k in cfg})
        if str(cfg.get('record', 'true')).lower() in ('true', '1', 'yes'):
            add_recorder(graph, Path(cfg['record_dir']).resolve() if cfg.get('record_dir') else _default_record_dir(graph))
        return graph_actions(graph)

    return LaunchDescription(declared + [OpaqueFunction(function=setup)])
