<?xml version="1.0"?>
<!-- A 5-joint collaborative-style arm whose chain ends at the flange (tip_link "flange"); beyond
     it, rigidly: a hand rest and a gripper stator (fixed joints, 0.82 kg together), and on the
     stator two gripper jaws on revolute joints (one mimics the other), to be merged at 0 or at
     their locked value. Written for exo's tests; figures of the order of 3-5 kg-payload arms. -->
<robot name="lab_cobot_gripper">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.008"/>
    </inertial>
  </link>
  <joint name="j1_base" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="2.0" effort="100"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 -0.01 0.04" rpy="0 0 0"/>
      <mass value="2.2"/>
      <inertia ixx="0.0070" ixy="0" ixz="0" iyy="0.0065" iyz="0" izz="0.0050"/>
    </inertial>
  </link>
  <joint name="j2_shoulder" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0.09 0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" velocity="2.0" effort="100"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.18" rpy="0.1 0 0"/>
      <mass value="3.4"/>
      <inertia ixx="0.045" ixy="0" ixz="0" iyy="0.045" iyz="0" izz="0.006"/>
    </inertial>
  </link>
  <joint name="j3_elbow" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 -0.07 0.36" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" velocity="2.5" effort="50"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.014" ixy="0" ixz="0" iyy="0.014" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <joint name="j4_wrist_pitch" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0.06 0.32" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" velocity="3.0" effort="15"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.0011" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="0.0007"/>
    </inertial>
  </link>
  <joint name="j5_wrist_roll" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.09" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="3.0" effort="15"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="link5"/>
    <child link="flange"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
  <link name="flange"/>
  <joint name="hand_rest_joint" type="fixed">
    <parent link="flange"/>
    <child link="hand_rest"/>
    <origin xyz="0.03 0 0.02" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="hand_rest">
    <inertial>
      <origin xyz="0.01 0 0.03" rpy="0 0 0.3"/>
      <mass value="0.37"/>
      <inertia ixx="0.00060" ixy="0" ixz="0" iyy="0.00045" iyz="0" izz="0.00030"/>
    </inertial>
  </link>
  <joint name="gripper_mount" type="fixed">
    <parent link="flange"/>
    <child link="gripper_stator"/>
    <origin xyz="0 0 0.01" rpy="0 0 0.7853981633974483"/>
  </joint>
  <link name="gripper_stator">
    <inertial>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <mass value="0.45"/>
      <inertia ixx="0.00050" ixy="0" ixz="0" iyy="0.00050" iyz="0" izz="0.00035"/>
    </inertial>
  </link>
  <joint name="jaw_left_joint" type="revolute">
    <parent link="gripper_stator"/>
    <child link="jaw_left"/>
    <origin xyz="0.02 0 0.09" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.8" velocity="2.0" effort="5"/>
  </joint>
  <link name="jaw_left">
    <inertial>
      <origin xyz="0.01 0 0.025" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.00001"/>
    </inertial>
  </link>
  <joint name="jaw_right_joint" type="revolute">
    <parent link="gripper_stator"/>
    <child link="jaw_right"/>
    <origin xyz="-0.02 0 0.09" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.8" velocity="2.0" effort="5"/>
    <mimic joint="jaw_left_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="jaw_right">
    <inertial>
      <origin xyz="-0.01 0 0.025" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.00001"/>
    </inertial>
  </link>
</robot>
