<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flap_msgs_py</name>
  <version>0.1.0</version>
  <description>Interface contract of the flapping-wing stack: topic names, QoS, frames, joint names, conversions, config loading, shared math (SO(3), signals, bias mixing), CDR codecs, MCAP bags, the graph launcher and the recorder node.</description>
  <maintainer email="flap-stack@example.org">flap stack developers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every import of this package, checked by tests/foundation/test_dependencies.py.
       Keys ending in -pip are PyPI packages (pinned in requirements.txt). -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>

  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
