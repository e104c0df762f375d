"""ros2 launch flap_msgs_py record_test.launch.py [count:=40] [record_dir:=DIR]: two talkers + the recorder."""
from flap_msgs_py.launch_graph import generate_graph_launch_description


def generate_launch_description():
    return generate_graph_launch_description('record_test')
