<?xml version="1.0"?>
<!-- A humanoid-style arm: a 3-joint shoulder (pitch, roll, yaw) through two links without
     <inertial> (massless, as urdfdom and pinocchio read them), then a massive upper arm, an
     elbow and a forearm. The torso is the fixed base. Written for exo's tests; segment figures
     of a mid-size humanoid. -->
<robot name="lab_humanoid_arm">
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="9.0"/>
      <inertia ixx="0.12" ixy="0" ixz="0" iyy="0.10" iyz="0" izz="0.06"/>
    </inertial>
  </link>
  <joint name="r_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="r_shoulder_pitch_link"/>
    <origin xyz="0 -0.19 0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" velocity="3.0" effort="40"/>
  </joint>
  <link name="r_shoulder_pitch_link"/>
  <joint name="r_shoulder_roll" type="revolute">
    <parent link="r_shoulder_pitch_link"/>
    <child link="r_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5" upper="0.3" velocity="3.0" effort="40"/>
  </joint>
  <link name="r_shoulder_roll_link">
    <visual><geometry><sphere radius="0.04"/></geometry></visual>
  </link>
  <joint name="r_shoulder_yaw" type="revolute">
    <parent link="r_shoulder_roll_link"/>
    <child link="r_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" velocity="3.0" effort="20"/>
  </joint>
  <link name="r_upper_arm">
    <inertial>
      <origin xyz="0.005 -0.01 -0.11" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0090" ixy="0.0002" ixz="0" iyy="0.0088" iyz="0.0001" izz="0.0016"/>
    </inertial>
  </link>
  <joint name="r_elbow" type="revolute">
    <parent link="r_upper_arm"/>
    <child link="r_forearm"/>
    <origin xyz="0 0 -0.26" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3" upper="0.0" velocity="3.0" effort="20"/>
  </joint>
  <link name="r_forearm">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.0055" ixy="0" ixz="0" iyy="0.0055" iyz="0" izz="0.0008"/>
    </inertial>
  </link>
</robot>
