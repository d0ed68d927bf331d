<?xml version="1.0"?>
<!-- A one-joint elbow exoskeleton: the upper-arm cuff is the fixed base (strapped to the
     subject), the forearm shell carries a strap and a hand grip on fixed joints.
     Written for exo's tests. -->
<robot name="elbow_exo">
  <link name="world"/>
  <joint name="mount" type="fixed">
    <parent link="world"/>
    <child link="upper_cuff"/>
    <origin xyz="0 0 1.2" rpy="0 0 0"/>
  </joint>
  <link name="upper_cuff">
    <inertial>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.0006"/>
    </inertial>
    <visual><geometry><mesh filename="package://elbow_exo_description/meshes/cuff.stl"/></geometry></visual>
  </link>
  <joint name="elbow_flexion" type="revolute">
    <parent link="upper_cuff"/>
    <child link="forearm_shell"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.3" velocity="4.0" effort="25.0"/>
    <dynamics damping="0.08" friction="0.12"/>
  </joint>
  <link name="forearm_shell">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <mass value="0.45"/>
      <inertia ixx="0.0021" ixy="0" ixz="0" iyy="0.0021" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <joint name="strap_mount" type="fixed">
    <parent link="forearm_shell"/>
    <child link="wrist_strap"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0.4"/>
  </joint>
  <link name="wrist_strap">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.00003"/>
    </inertial>
  </link>
  <joint name="grip_mount" type="fixed">
    <parent link="wrist_strap"/>
    <child link="hand_grip"/>
    <origin xyz="0 0 -0.06" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="hand_grip">
    <inertial>
      <origin xyz="0 0.02 0" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="0.00006" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.00006"/>
    </inertial>
  </link>
</robot>
