<?xml version="1.0"?>
<!-- A 5-joint arm with two continuous joints (base yaw and wrist roll, <limit> with velocity and
     effort only, as the URDF specification has it): exo takes [-π, π] for them unless given a
     range (limits= in Python, the limits option of exo run and exo info). Written for exo's tests; figures of a light 2-3 kg-payload arm. -->
<robot name="lab_continuous">
  <link name="base"/>
  <joint name="base_yaw" type="continuous">
    <parent link="base"/>
    <child link="turret"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit velocity="2.0" effort="40"/>
    <dynamics damping="0.05" friction="0.1"/>
  </joint>
  <link name="turret">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.0030" ixy="0" ixz="0" iyy="0.0030" iyz="0" izz="0.0022"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/>
    <child link="upper"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.7" upper="1.7" velocity="2.0" effort="40"/>
  </joint>
  <link name="upper">
    <inertial>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.0012"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper"/>
    <child link="fore"/>
    <origin xyz="0 0 0.28" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3" upper="2.3" velocity="2.5" effort="20"/>
  </joint>
  <link name="fore">
    <inertial>
      <origin xyz="0 0 0.11" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0045" ixy="0" ixz="0" iyy="0.0045" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="fore"/>
    <child link="wrist"/>
    <origin xyz="0 0 0.24" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.8" velocity="3.0" effort="6"/>
  </joint>
  <link name="wrist">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.00030" ixy="0" ixz="0" iyy="0.00030" iyz="0" izz="0.00020"/>
    </inertial>
  </link>
  <joint name="wrist_roll" type="continuous">
    <parent link="wrist"/>
    <child link="tool"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit velocity="4.0" effort="3"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0.01 0 0.03" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.00015" iyz="0" izz="0.00010"/>
    </inertial>
  </link>
</robot>
