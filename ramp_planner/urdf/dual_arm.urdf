<?xml version="1.0"?>
<!--
  The dual-arm air-floating robot of the RAMP paper's experiment (Tohoku Space Robotics Lab).
  Planar: the root joint (base x, y, yaw on the air bearing) is added by the loader
  (ramp_planner.robots, Pinocchio's planar joint); every joint turns about z; no gravity acts in
  the plane.

  Sources (see shared/reference/robots.md): base 160 x 295 mm, 8.524 kg, Izz 0.12 kg m^2;
  links 1..3 of each limb 608.0 / 626.2 / 248.1 g, Izz 1.6e-3 / 7.1e-4 / 2.0e-4 kg m^2 (the
  paper's Table II, used unchanged).

  Link lengths (our choice): 0.18, 0.12 and 0.10 m. The table's "size" column (25, 17.5,
  87.25 mm) cannot be lengths if a 0.15 m stride at 0.07 m step height is to be reachable. We take
  for each link the length of the uniform rod that has the table's mass and Izz,
  L = sqrt(12 Izz / m) = 0.178, 0.117, 0.098 m, rounded to 0.18, 0.12, 0.10 m; that keeps
  geometry and inertia consistent. With the shoulders at the lower corners of the base and the
  stance of dual_arm.srdf (grippers 0.30 m below the shoulders, 0.075 m inboard of them) the
  wrist stays between 0.13 and 0.21 m from the shoulder over the whole step, inside the
  0.06 to 0.30 m annulus the first two links reach (tested in test/test_kinematics.py).

  Limbs: "fixed" (left, -x) is bolted to the plate carrying the F/T sensor; "swing" (right, +x)
  steps along +x. Joint 1's zero points the limb straight down (-y of the base), so that a
  stance with the elbows out is symmetric, far from the limits. The gripper frame is the tip of
  link 3, its x axis along the link.
  Assumptions (no public source): CoMs at mid-link; out-of-plane inertias Ixx = Iyy = Izz / 2
  (they do not enter planar motion); joint limits +-150 deg, 2.0 rad/s, 10 N m.
-->
<robot name="dual_arm">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.9 1"/></material>
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="8.5240"/>
      <inertia ixx="0.06" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.12"/></inertial>
    <visual><geometry><box size="0.295 0.160 0.05"/></geometry><material name="grey"/></visual>
  </link>
  <!-- limb fixed: shoulder at the base corner (-0.1475, -0.08) -->
  <joint name="fixed_joint1" type="revolute">
    <parent link="base_link"/><child link="fixed_link1"/>
    <origin xyz="-0.1475 -0.08 0" rpy="0 0 -1.570796327"/><axis xyz="0 0 1"/>
    <limit lower="-2.617994" upper="2.617994" velocity="2.0" effort="10.0"/>
  </joint>
  <link name="fixed_link1">
    <inertial><origin xyz="0.09 0 0"/><mass value="0.6080"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0016"/></inertial>
    <visual><origin xyz="0.09 0 0"/><geometry><box size="0.18 0.03 0.03"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="fixed_joint2" type="revolute">
    <parent link="fixed_link1"/><child link="fixed_link2"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.617994" upper="2.617994" velocity="2.0" effort="10.0"/>
  </joint>
  <link name="fixed_link2">
    <inertial><origin xyz="0.06 0 0"/><mass value="0.6262"/>
      <inertia ixx="0.000355" ixy="0" ixz="0" iyy="0.000355" iyz="0" izz="0.00071"/></inertial>
    <visual><origin xyz="0.06 0 0"/><geometry><box size="0.12 0.03 0.03"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="fixed_joint3" type="revolute">
    <parent link="fixed_link2"/><child link="fixed_link3"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.617994" upper="2.617994" velocity="2.0" effort="10.0"/>
  </joint>
  <link name="fixed_link3">
    <inertial><origin xyz="0.05 0 0"/><mass value="0.2481"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0002"/></inertial>
    <visual><origin xyz="0.05 0 0"/><geometry><box size="0.1 0.03 0.03"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="fixed_gripper_joint" type="fixed">
    <parent link="fixed_link3"/><child link="fixed_gripper"/><origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="fixed_gripper"/>
  <!-- limb swing: shoulder at the base corner (0.1475, -0.08) -->
  <joint name="swing_joint1" type="revolute">
    <parent link="base_link"/><child link="swing_link1"/>
    <origin xyz="0.1475 -0.08 0" rpy="0 0 -1.570796327"/><axis xyz="0 0 1"/>
    <limit lower="-2.617994" upper="2.617994" velocity="2.0" effort="10.0"/>
  </joint>
  <link name="swing_link1">
    <inertial><origin xyz="0.09 0 0"/><mass value="0.6080"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0016"/></inertial>
    <visual><origin xyz="0.09 0 0"/><geometry><box size="0.18 0.03 0.03"/></geometry><material name="blue"/></visual>
  </link>
  <joint name="swing_joint2" type="revolute">
    <parent link="swing_link1"/><child link="swing_link2"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.617994" upper="2.617994" velocity="2.0" effort="10.0"/>
  </joint>
  <link name="swing_link2">
    <inertial><origin xyz="0.06 0 0"/><mass value="0.6262"/>
      <inertia ixx="0.000355" ixy="0" ixz="0" iyy="0.000355" iyz="0" izz="0.00071"/></inertial>
    <visual><origin xyz="0.06 0 0"/><geometry><box size="0.12 0.03 0.03"/></geometry><material name="blue"/></visual>
  </link>
  <joint name="swing_joint3" type="revolute">
    <parent link="swing_link2"/><child link="swing_link3"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.617994" upper="2.617994" velocity="2.0" effort="10.0"/>
  </joint>
  <link name="swing_link3">
    <inertial><origin xyz="0.05 0 0"/><mass value="0.2481"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0002"/></inertial>
    <visual><origin xyz="0.05 0 0"/><geometry><box size="0.1 0.03 0.03"/></geometry><material name="blue"/></visual>
  </link>
  <joint name="swing_gripper_joint" type="fixed">
    <parent link="swing_link3"/><child link="swing_gripper"/><origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="swing_gripper"/>
</robot>
