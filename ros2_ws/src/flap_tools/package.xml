<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flap_tools</name>
  <version>0.1.0</version>
  <description>Tools that combine the packages: the embedded runner, analysis and reports, replay, flight-log import, sweeps, benchmarks, rendering, the demo and the flap command.</description>
  <maintainer email="flap-stack@example.org">flap stack developers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every import of this package, checked by tests/foundation/test_dependencies.py.
       Keys ending in -pip are PyPI packages (pinned in requirements.txt). -->
  <exec_depend>flap_msgs_py</exec_depend>
  <exec_depend>flap_sim</exec_depend>
  <exec_depend>flap_control</exec_depend>
  <exec_depend>flap_bridge</exec_depend>

  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>

  <exec_depend>python3-dask</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <exec_depend>python3-gymnasium-pip</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-mcap-ros2-support-pip</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-pyarrow</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
