<?xml version="1.0"?>
<!-- A 4-joint desk arm ending in a two-finger gripper (one finger mimics the other).
     Written for exo's tests; the figures are of the order of small hobby/education arms. -->
<robot name="deskarm">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.85"/>
      <inertia ixx="0.0011" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="0.0016"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://deskarm_description/meshes/visual/base.dae"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://deskarm_description/meshes/collision/base.stl" scale="0.001 0.001 0.001"/></geometry>
    </collision>
  </link>

  <joint name="shoulder_pan" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.072" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" velocity="3.1" effort="4.0"/>
    <dynamics damping="0.02" friction="0.03"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0.0 0.0 0.025" rpy="0 0 0"/>
      <mass value="0.32"/>
      <inertia ixx="0.00021" ixy="0" ixz="0" iyy="0.00024" iyz="0" izz="0.00016"/>
    </inertial>
    <visual><geometry><mesh filename="package://deskarm_description/meshes/visual/shoulder.dae"/></geometry></visual>
    <collision><geometry><cylinder radius="0.035" length="0.06"/></geometry></collision>
  </link>

  <joint name="shoulder_lift" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.041" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.9" velocity="3.1" effort="6.0"/>
    <dynamics damping="0.03" friction="0.05"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="0.012 0 0.08" rpy="0 0.15 0"/>
      <mass value="0.41"/>
      <inertia ixx="0.00102" ixy="0" ixz="0.00001" iyy="0.00105" iyz="0" izz="0.00012"/>
    </inertial>
    <visual><geometry><mesh filename="package://deskarm_description/meshes/visual/upper_arm.dae"/></geometry></visual>
    <collision><geometry><box size="0.04 0.04 0.16"/></geometry></collision>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0.024 0 0.128" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" velocity="3.1" effort="4.0"/>
    <dynamics damping="0.02" friction="0.04"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="0.07 0 0" rpy="0 0 0"/>
      <mass value="0.28"/>
      <inertia ixx="0.00008" ixy="0" ixz="0" iyy="0.00052" iyz="0" izz="0.00050"/>
    </inertial>
    <visual><geometry><mesh filename="package://deskarm_description/meshes/visual/forearm.dae"/></geometry></visual>
  </link>

  <joint name="wrist_pitch" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_link"/>
    <origin xyz="0.124 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="2.1" velocity="3.1" effort="2.5"/>
    <dynamics damping="0.01" friction="0.02"/>
  </joint>
  <link name="wrist_link">
    <inertial>
      <origin xyz="0.03 0 0.004" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="0.00003" ixy="0" ixz="0" iyy="0.00005" iyz="0" izz="0.00005"/>
    </inertial>
    <visual><geometry><mesh filename="package://deskarm_description/meshes/visual/wrist.dae"/></geometry></visual>
  </link>

  <joint name="gripper_mount" type="fixed">
    <parent link="wrist_link"/>
    <child link="gripper_link"/>
    <origin xyz="0.062 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="gripper_link">
    <inertial>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <mass value="0.09"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00003" iyz="0" izz="0.00003"/>
    </inertial>
    <visual><geometry><mesh filename="package://deskarm_description/meshes/visual/gripper.dae"/></geometry></visual>
  </link>

  <joint name="finger_left_joint" type="prismatic">
    <parent link="gripper_link"/>
    <child link="finger_left_link"/>
    <origin xyz="0.045 0.008 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.018" velocity="0.05" effort="5"/>
  </joint>
  <link name="finger_left_link">
    <inertial>
      <origin xyz="0.012 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="0.000001" ixy="0" ixz="0" iyy="0.000002" iyz="0" izz="0.000002"/>
    </inertial>
    <visual><geometry><mesh filename="package://deskarm_description/meshes/visual/finger.dae"/></geometry></visual>
  </link>

  <joint name="finger_right_joint" type="prismatic">
    <parent link="gripper_link"/>
    <child link="finger_right_link"/>
    <origin xyz="0.045 -0.008 0" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.018" velocity="0.05" effort="5"/>
    <mimic joint="finger_left_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="finger_right_link">
    <inertial>
      <origin xyz="0.012 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="0.000001" ixy="0" ixz="0" iyy="0.000002" iyz="0" izz="0.000002"/>
    </inertial>
    <visual><geometry><mesh filename="package://deskarm_description/meshes/visual/finger.dae"/></geometry></visual>
  </link>

  <transmission name="shoulder_pan_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder_pan"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="shoulder_pan_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <gazebo><plugin name="gazebo_ros_control" filename="libgazebo_ros_control.so"/></gazebo>
</robot>
