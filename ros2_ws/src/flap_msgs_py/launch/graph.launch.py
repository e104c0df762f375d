"""ros2 launch flap_msgs_py graph.launch.py graph:=<graph YAML or name> [record:=false] [record_dir:=DIR] [arg:=value ...]"""
from flap_msgs_py.launch_graph import generate_graph_launch_description


def generate_launch_description():
    return generate_graph_launch_description(None)
