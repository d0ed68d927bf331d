<?xml version="1.0"?>
<!-- A bilateral upper-limb exoskeleton: a torso frame carrying a left and a right 5-joint arm on
     tilted shoulder mounts (a tree). Written for exo's tests. -->
<robot name="bilateral_exo">
  <link name="torso">
    <inertial><origin xyz="0 0 0.25"/><mass value="6.5"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.18" iyz="0" izz="0.05"/></inertial>
    <visual><geometry><mesh filename="package://bilateral_exo_description/meshes/torso.stl"/></geometry></visual>
  </link>
  <joint name="left_shoulder_mount" type="fixed">
    <parent link="torso"/>
    <child link="left_shoulder_base"/>
    <origin xyz="0 0.19 0.42" rpy="-0.2 0 0.1"/>
  </joint>
  <link name="left_shoulder_base">
    <inertial><origin xyz="0 0 0.03"/><mass value="0.9"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="left_shoulder_abduction" type="revolute">
    <parent link="left_shoulder_base"/>
    <child link="left_upper_arm_cuff"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.3" upper="1.6" velocity="3.0" effort="60"/>
    <dynamics damping="0.1" friction="0.15"/>
  </joint>
  <link name="left_upper_arm_cuff">
    <inertial><origin xyz="0 0.02 -0.13"/><mass value="1.8"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.013" iyz="0" izz="0.003"/></inertial>
  </link>
  <joint name="left_shoulder_flexion" type="revolute">
    <parent link="left_upper_arm_cuff"/>
    <child link="left_upper_arm_shell"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="2.8" velocity="3.0" effort="60"/>
    <dynamics damping="0.1" friction="0.15"/>
  </joint>
  <link name="left_upper_arm_shell">
    <inertial><origin xyz="0.01 0 -0.09"/><mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0004"/></inertial>
  </link>
  <joint name="left_shoulder_rotation" type="revolute">
    <parent link="left_upper_arm_shell"/>
    <child link="left_upper_arm"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0" upper="1.2" velocity="3.0" effort="30"/>
    <dynamics damping="0.1" friction="0.15"/>
  </joint>
  <link name="left_upper_arm">
    <inertial><origin xyz="0 0 -0.12"/><mass value="1.2"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="left_elbow_flexion" type="revolute">
    <parent link="left_upper_arm"/>
    <child link="left_forearm"/>
    <origin xyz="0 0 -0.28" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.4" velocity="4.0" effort="30"/>
    <dynamics damping="0.1" friction="0.15"/>
  </joint>
  <link name="left_forearm">
    <inertial><origin xyz="0 0 -0.12"/><mass value="1.1"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.0008"/></inertial>
  </link>
  <joint name="left_wrist_pronation" type="revolute">
    <parent link="left_forearm"/>
    <child link="left_hand"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.3" upper="1.3" velocity="4.0" effort="10"/>
    <dynamics damping="0.1" friction="0.15"/>
  </joint>
  <link name="left_hand">
    <inertial><origin xyz="0 0.01 -0.06"/><mass value="0.5"/>
      <inertia ixx="0.0009" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="0.0004"/></inertial>
  </link>
  <joint name="left_handle_mount" type="fixed">
    <parent link="left_hand"/>
    <child link="left_handle"/>
    <origin xyz="0 0 -0.09" rpy="0 0.3 0"/>
  </joint>
  <link name="left_handle">
    <inertial><origin xyz="0 0 -0.02"/><mass value="0.2"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="right_shoulder_mount" type="fixed">
    <parent link="torso"/>
    <child link="right_shoulder_base"/>
    <origin xyz="0 -0.19 0.42" rpy="0.2 0 -0.1"/>
  </joint>
  <link name="right_shoulder_base">
    <inertial><origin xyz="0 0 0.03"/><mass value="0.9"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="right_shoulder_abduction" type="revolute">
    <parent link="right_shoulder_base"/>
    <child link="right_upper_arm_cuff"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.3" upper="1.6" velocity="3.0" effort="60"/>
    <dynamics damping="0.1" friction="0.15"/>
  </joint>
  <link name="right_upper_arm_cuff">
    <inertial><origin xyz="0 -0.02 -0.13"/><mass value="1.8"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.013" iyz="0" izz="0.003"/></inertial>
  </link>
  <joint name="right_shoulder_flexion" type="revolute">
    <parent link="right_upper_arm_cuff"/>
    <child link="right_upper_arm_shell"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="2.8" velocity="3.0" effort="60"/>
    <dynamics damping="0.1" friction="0.15"/>
  </joint>
  <link name="right_upper_arm_shell">
    <inertial><origin xyz="0.01 0 -0.09"/><mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0004"/></inertial>
  </link>
  <joint name="right_shoulder_rotation" type="revolute">
    <parent link="right_upper_arm_shell"/>
    <child link="right_upper_arm"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0" upper="1.2" velocity="3.0" effort="30"/>
    <dynamics damping="0.1" friction="0.15"/>
  </joint>
  <link name="right_upper_arm">
    <inertial><origin xyz="0 0 -0.12"/><mass value="1.2"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="right_elbow_flexion" type="revolute">
    <parent link="right_upper_arm"/>
    <child link="right_forearm"/>
    <origin xyz="0 0 -0.28" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.4" velocity="4.0" effort="30"/>
    <dynamics damping="0.1" friction="0.15"/>
  </joint>
  <link name="right_forearm">
    <inertial><origin xyz="0 0 -0.12"/><mass value="1.1"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.0008"/></inertial>
  </link>
  <joint name="right_wrist_pronation" type="revolute">
    <parent link="right_forearm"/>
    <child link="right_hand"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.3" upper="1.3" velocity="4.0" effort="10"/>
    <dynamics damping="0.1" friction="0.15"/>
  </joint>
  <link name="right_hand">
    <inertial><origin xyz="0 -0.01 -0.06"/><mass value="0.5"/>
      <inertia ixx="0.0009" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="0.0004"/></inertial>
  </link>
  <joint name="right_handle_mount" type="fixed">
    <parent link="right_hand"/>
    <child link="right_handle"/>
    <origin xyz="0 0 -0.09" rpy="0 0.3 0"/>
  </joint>
  <link name="right_handle">
    <inertial><origin xyz="0 0 -0.02"/><mass value="0.2"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/></inertial>
  </link>
</robot>
