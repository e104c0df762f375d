"""ros2 launch flap_msgs_py closed_loop.launch.py [arg:=value ...] [record:=false] [record_dir:=DIR]: config/graphs/closed_loop.yaml."""
from flap_msgs_py.launch_graph import generate_graph_launch_description


def generate_launch_description():
    return generate_graph_launch_description('closed_loop')
