<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ramp_sim_bridge</name>
  <version>0.1.0</version>
  <description>Emulated HubRobo and dual-arm air-floating robot: free-floating dynamics, compliant gripper contacts and detachment, behind the robots' ROS 2 interface.</description>
  <maintainer email="ramp-stack@users.noreply.github.com">RAMP stack developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ramp_planner</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
