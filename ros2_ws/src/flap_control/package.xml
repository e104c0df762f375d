<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flap_control</name>
  <version>0.1.0</version>
  <description>Flight control: angular-rate filter, ESO, SO(3) attitude controllers, trajectory controllers, differential tracker, allocation, reference tasks and their nodes.</description>
  <maintainer email="flap-stack@example.org">flap stack developers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every import of this package, checked by tests/foundation/test_dependencies.py.
       Keys ending in -pip are PyPI packages (pinned in requirements.txt). -->
  <exec_depend>flap_msgs_py</exec_depend>

  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>

  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
