<?xml version="1.0"?>
<!--
  HubRobo, the Tohoku Space Robotics Lab's insect-type quadruped, as simulated in the RAMP paper.

  Sources (see shared/reference/robots.md):
  - masses and principal inertias: the paper's Table I, used unchanged; the link frames' x axis
    runs along the link, so the table's Ixx/Iyy/Izz are taken about those axes at the link CoM;
  - kinematics: the lab's public ClimbLab simulator, HubRobo v3.2 link parameters: hips at
    (+-0.054, +-0.054, 0) m with yaw offsets 45/135/225/315 deg, coxa offset 0.0284 m horizontal
    and 0.0175 m vertical (the coxa drops below the base plate here; the source gives no sign),
    femur 0.107 m, tibia to gripper palm 0.143 m;
  - joint limits: joint 1 [-60, 60] deg, joint 2 [-60, 90] deg, joint 3 [-160, 0] deg. The pitch
    axes point along -y of the leg frame, so that a positive joint 2 lifts the femur and a
    negative joint 3 folds the tibia down: the convention under which ClimbLab's default stance
    (feet 0.14 m out along x and y, base 0.11 m high) lies inside those limits.
  Assumptions (no public source): CoMs at the middle of each link (the tibia's includes the
  gripper); joint speed limit 5.0 rad/s and torque limit 1.5 N m (Dynamixel XL430-class servos).
  Total mass 0.4417 + 4 (0.2056 + 0.0273 + 0.2202) = 2.2541 kg.
-->
<robot name="hubrobo">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="0.4417"/>
      <inertia ixx="9.2e-4" ixy="0" ixz="0" iyy="1.4e-3" iyz="0" izz="1.3e-3"/></inertial>
    <visual><geometry><box size="0.108 0.108 0.03"/></geometry><material name="grey"/></visual>
  </link>
  <!-- leg lf: hip at (0.054, 0.054, 0), yaw offset 45 deg -->
  <joint name="lf_joint1" type="revolute">
    <parent link="base_link"/><child link="lf_coxa"/>
    <origin xyz="0.054 0.054 0" rpy="0 0 0.785398163"/><axis xyz="0 0 1"/>
    <limit lower="-1.047198" upper="1.047198" velocity="5.0" effort="1.5"/>
  </joint>
  <link name="lf_coxa">
    <inertial><origin xyz="0.0142 0 -0.00875"/><mass value="0.2056"/>
      <inertia ixx="4.2e-5" ixy="0" ixz="0" iyy="2.8e-5" iyz="0" izz="2.8e-5"/></inertial>
    <visual><origin xyz="0.0142 0 -0.00875"/><geometry><box size="0.0285 0.024 0.0175"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="lf_joint2" type="revolute">
    <parent link="lf_coxa"/><child link="lf_femur"/>
    <origin xyz="0.0284 0 -0.0175" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.047198" upper="1.570796" velocity="5.0" effort="1.5"/>
  </joint>
  <link name="lf_femur">
    <inertial><origin xyz="0.0535 0 0"/><mass value="0.0273"/>
      <inertia ixx="1.5e-5" ixy="0" ixz="0" iyy="2.4e-5" iyz="0" izz="3.7e-5"/></inertial>
    <visual><origin xyz="0.0535 0 0"/><geometry><box size="0.107 0.02 0.01"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="lf_joint3" type="revolute">
    <parent link="lf_femur"/><child link="lf_tibia"/>
    <origin xyz="0.107 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.792527" upper="0.000000" velocity="5.0" effort="1.5"/>
  </joint>
  <link name="lf_tibia">
    <inertial><origin xyz="0.0715 0 0"/><mass value="0.2202"/>
      <inertia ixx="2.2e-5" ixy="0" ixz="0" iyy="1.8e-5" iyz="0" izz="1.2e-5"/></inertial>
    <visual><origin xyz="0.0715 0 0"/><geometry><box size="0.143 0.02 0.02"/></geometry><material name="orange"/></visual>
  </link>
  <joint name="lf_gripper_joint" type="fixed">
    <parent link="lf_tibia"/><child link="lf_gripper"/><origin xyz="0.143 0 0" rpy="0 0 0"/>
  </joint>
  <link name="lf_gripper"/>
  <!-- leg lh: hip at (-0.054, 0.054, 0), yaw offset 135 deg -->
  <joint name="lh_joint1" type="revolute">
    <parent link="base_link"/><child link="lh_coxa"/>
    <origin xyz="-0.054 0.054 0" rpy="0 0 2.356194490"/><axis xyz="0 0 1"/>
    <limit lower="-1.047198" upper="1.047198" velocity="5.0" effort="1.5"/>
  </joint>
  <link name="lh_coxa">
    <inertial><origin xyz="0.0142 0 -0.00875"/><mass value="0.2056"/>
      <inertia ixx="4.2e-5" ixy="0" ixz="0" iyy="2.8e-5" iyz="0" izz="2.8e-5"/></inertial>
    <visual><origin xyz="0.0142 0 -0.00875"/><geometry><box size="0.0285 0.024 0.0175"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="lh_joint2" type="revolute">
    <parent link="lh_coxa"/><child link="lh_femur"/>
    <origin xyz="0.0284 0 -0.0175" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.047198" upper="1.570796" velocity="5.0" effort="1.5"/>
  </joint>
  <link name="lh_femur">
    <inertial><origin xyz="0.0535 0 0"/><mass value="0.0273"/>
      <inertia ixx="1.5e-5" ixy="0" ixz="0" iyy="2.4e-5" iyz="0" izz="3.7e-5"/></inertial>
    <visual><origin xyz="0.0535 0 0"/><geometry><box size="0.107 0.02 0.01"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="lh_joint3" type="revolute">
    <parent link="lh_femur"/><child link="lh_tibia"/>
    <origin xyz="0.107 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.792527" upper="0.000000" velocity="5.0" effort="1.5"/>
  </joint>
  <link name="lh_tibia">
    <inertial><origin xyz="0.0715 0 0"/><mass value="0.2202"/>
      <inertia ixx="2.2e-5" ixy="0" ixz="0" iyy="1.8e-5" iyz="0" izz="1.2e-5"/></inertial>
    <visual><origin xyz="0.0715 0 0"/><geometry><box size="0.143 0.02 0.02"/></geometry><material name="orange"/></visual>
  </link>
  <joint name="lh_gripper_joint" type="fixed">
    <parent link="lh_tibia"/><child link="lh_gripper"/><origin xyz="0.143 0 0" rpy="0 0 0"/>
  </joint>
  <link name="lh_gripper"/>
  <!-- leg rh: hip at (-0.054, -0.054, 0), yaw offset 225 deg -->
  <joint name="rh_joint1" type="revolute">
    <parent link="base_link"/><child link="rh_coxa"/>
    <origin xyz="-0.054 -0.054 0" rpy="0 0 3.926990817"/><axis xyz="0 0 1"/>
    <limit lower="-1.047198" upper="1.047198" velocity="5.0" effort="1.5"/>
  </joint>
  <link name="rh_coxa">
    <inertial><origin xyz="0.0142 0 -0.00875"/><mass value="0.2056"/>
      <inertia ixx="4.2e-5" ixy="0" ixz="0" iyy="2.8e-5" iyz="0" izz="2.8e-5"/></inertial>
    <visual><origin xyz="0.0142 0 -0.00875"/><geometry><box size="0.0285 0.024 0.0175"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="rh_joint2" type="revolute">
    <parent link="rh_coxa"/><child link="rh_femur"/>
    <origin xyz="0.0284 0 -0.0175" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.047198" upper="1.570796" velocity="5.0" effort="1.5"/>
  </joint>
  <link name="rh_femur">
    <inertial><origin xyz="0.0535 0 0"/><mass value="0.0273"/>
      <inertia ixx="1.5e-5" ixy="0" ixz="0" iyy="2.4e-5" iyz="0" izz="3.7e-5"/></inertial>
    <visual><origin xyz="0.0535 0 0"/><geometry><box size="0.107 0.02 0.01"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="rh_joint3" type="revolute">
    <parent link="rh_femur"/><child link="rh_tibia"/>
    <origin xyz="0.107 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.792527" upper="0.000000" velocity="5.0" effort="1.5"/>
  </joint>
  <link name="rh_tibia">
    <inertial><origin xyz="0.0715 0 0"/><mass value="0.2202"/>
      <inertia ixx="2.2e-5" ixy="0" ixz="0" iyy="1.8e-5" iyz="0" izz="1.2e-5"/></inertial>
    <visual><origin xyz="0.0715 0 0"/><geometry><box size="0.143 0.02 0.02"/></geometry><material name="orange"/></visual>
  </link>
  <joint name="rh_gripper_joint" type="fixed">
    <parent link="rh_tibia"/><child link="rh_gripper"/><origin xyz="0.143 0 0" rpy="0 0 0"/>
  </joint>
  <link name="rh_gripper"/>
  <!-- leg rf: hip at (0.054, -0.054, 0), yaw offset 315 deg -->
  <joint name="rf_joint1" type="revolute">
    <parent link="base_link"/><child link="rf_coxa"/>
    <origin xyz="0.054 -0.054 0" rpy="0 0 5.497787144"/><axis xyz="0 0 1"/>
    <limit lower="-1.047198" upper="1.047198" velocity="5.0" effort="1.5"/>
  </joint>
  <link name="rf_coxa">
    <inertial><origin xyz="0.0142 0 -0.00875"/><mass value="0.2056"/>
      <inertia ixx="4.2e-5" ixy="0" ixz="0" iyy="2.8e-5" iyz="0" izz="2.8e-5"/></inertial>
    <visual><origin xyz="0.0142 0 -0.00875"/><geometry><box size="0.0285 0.024 0.0175"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="rf_joint2" type="revolute">
    <parent link="rf_coxa"/><child link="rf_femur"/>
    <origin xyz="0.0284 0 -0.0175" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.047198" upper="1.570796" velocity="5.0" effort="1.5"/>
  </joint>
  <link name="rf_femur">
    <inertial><origin xyz="0.0535 0 0"/><mass value="0.0273"/>
      <inertia ixx="1.5e-5" ixy="0" ixz="0" iyy="2.4e-5" iyz="0" izz="3.7e-5"/></inertial>
    <visual><origin xyz="0.0535 0 0"/><geometry><box size="0.107 0.02 0.01"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="rf_joint3" type="revolute">
    <parent link="rf_femur"/><child link="rf_tibia"/>
    <origin xyz="0.107 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.792527" upper="0.000000" velocity="5.0" effort="1.5"/>
  </joint>
  <link name="rf_tibia">
    <inertial><origin xyz="0.0715 0 0"/><mass value="0.2202"/>
      <inertia ixx="2.2e-5" ixy="0" ixz="0" iyy="1.8e-5" iyz="0" izz="1.2e-5"/></inertial>
    <visual><origin xyz="0.0715 0 0"/><geometry><box size="0.143 0.02 0.02"/></geometry><material name="orange"/></visual>
  </link>
  <joint name="rf_gripper_joint" type="fixed">
    <parent link="rf_tibia"/><child link="rf_gripper"/><origin xyz="0.143 0 0" rpy="0 0 0"/>
  </joint>
  <link name="rf_gripper"/>
</robot>
