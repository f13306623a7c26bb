<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ramp_bringup_scripts</name>
  <version>0.1.0</version>
  <description>Scenario runner, MCAP recording, replay and reports of the RAMP stack.</description>
  <maintainer email="ramp-stack@users.noreply.github.com">RAMP stack developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- mcap (the MCAP library) comes from PyPI: requirements.txt -->
  <exec_depend>ramp_msgs_py</exec_depend>
  <exec_depend>ramp_planner</exec_depend>
  <exec_depend>ramp_sim_bridge</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
