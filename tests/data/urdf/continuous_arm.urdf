<?xml version="1.0"?>
<!-- A 4-joint arm whose base yaw and wrist roll are continuous joints (no position limits).
     Written for exo's tests. -->
<robot name="continuous_arm">
  <link name="base_link"/>
  <joint name="base_yaw" type="continuous">
    <parent link="base_link"/>
    <child link="turret"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit velocity="2.0" effort="20.0"/>
    <dynamics damping="0.05" friction="0.1"/>
  </joint>
  <link name="turret">
    <inertial><origin xyz="0 0 0.04"/><mass value="1.1"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0015"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" velocity="2.0" effort="30.0"/>
  </joint>
  <link name="upper_arm">
    <inertial><origin xyz="0 0 0.15"/><mass value="1.4"/>
      <inertia ixx="0.011" ixy="0" ixz="0" iyy="0.011" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" velocity="2.5" effort="15.0"/>
  </joint>
  <link name="forearm">
    <inertial><origin xyz="0 0 0.12"/><mass value="0.8"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0005"/></inertial>
  </link>
  <joint name="wrist_roll" type="continuous">
    <parent link="forearm"/>
    <child link="hand"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit velocity="4.0" effort="5.0"/>
  </joint>
  <link name="hand">
    <inertial><origin xyz="0.01 0 0.04"/><mass value="0.3"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0002"/></inertial>
  </link>
</robot>
