<?xml version="1.0"?>
<!-- A light 4-joint desk arm (base yaw, shoulder, elbow and wrist pitch; links of
     80-350 g, servo-class effort limits): the light arm of exo tune's tests. Written for exo. -->
<robot name="lab_tune_4dof">
  <link name="base"/>
  <joint name="base_yaw" type="revolute">
    <parent link="base"/>
    <child link="turntable"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" velocity="4.0" effort="3.0"/>
  </joint>
  <link name="turntable">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.000387917" ixy="0" ixz="0" iyy="0.000387917" iyz="0" izz="0.00063"/>
    </inertial>
  </link>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="turntable"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" velocity="4.0" effort="3.0"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.00049375" ixy="0" ixz="0" iyy="0.00049375" iyz="0" izz="5e-05"/>
    </inertial>
  </link>
  <joint name="elbow_pitch" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.4" upper="1.4" velocity="5.0" effort="2.0"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.000289687" ixy="0" ixz="0" iyy="0.000289687" iyz="0" izz="1.6875e-05"/>
    </inertial>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="forearm"/>
    <child link="hand"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" velocity="6.0" effort="1.0"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="2.85e-05" ixy="0" ixz="0" iyy="2.85e-05" iyz="0" izz="9e-06"/>
    </inertial>
  </link>
</robot>
