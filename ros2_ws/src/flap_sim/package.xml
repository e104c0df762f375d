<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flap_sim</name>
  <version>0.1.0</version>
  <description>MuJoCo simulator of flapping-wing robots with quasi-steady blade-element aerodynamics, its ROS node and the aerodynamic studies.</description>
  <maintainer email="flap-stack@example.org">flap stack developers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every import of this package, checked by tests/foundation/test_dependencies.py.
       Keys ending in -pip are PyPI packages (pinned in requirements.txt). -->
  <exec_depend>flap_msgs_py</exec_depend>

  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>

  <exec_depend>python3-gymnasium-pip</exec_depend>
  <exec_depend>python3-llvmlite</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-trimesh-pip</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
