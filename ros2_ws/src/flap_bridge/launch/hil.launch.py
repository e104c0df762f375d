"""ros2 launch flap_bridge hil.launch.py [duration_s:=5.0] [protocol:=sbus] [record_dir:=DIR]:
hardware in the loop without hardware (config/graphs/hil.yaml), the same graph as `flap launch hil`."""
from flap_msgs_py.launch_graph import generate_graph_launch_description


def generate_launch_description():
    return generate_graph_launch_description('hil')
