<?xml version="1.0"?>
<!-- A 7-joint redundant arm with +-90 degree rpy joint frames and a flange on a fixed joint.
     Written for exo's tests; the layout is the usual one of 7-DOF arms, the figures are round. -->
<robot name="arm7">
  <link name="arm7_link0">
    <inertial><origin xyz="-0.04 0 0.05"/><mass value="2.8"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.013"/></inertial>
    <visual><geometry><mesh filename="package://arm7_description/meshes/link0.dae"/></geometry></visual>
  </link>
  <joint name="arm7_joint1" type="revolute">
    <parent link="arm7_link0"/>
    <child link="arm7_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="2.2" effort="87"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <link name="arm7_link1">
    <inertial><origin xyz="0 -0.03 -0.07" rpy="0.1 -0.2 0.3"/><mass value="3.9"/>
      <inertia ixx="0.7" ixy="0" ixz="0" iyy="0.7" iyz="0" izz="0.009"/></inertial>
    <visual><geometry><mesh filename="package://arm7_description/meshes/link1.dae"/></geometry></visual>
  </link>
  <joint name="arm7_joint2" type="revolute">
    <parent link="arm7_link1"/>
    <child link="arm7_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.76" upper="1.76" velocity="2.2" effort="87"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <link name="arm7_link2">
    <inertial><origin xyz="0 -0.07 0.03" rpy="0.1 -0.2 0.3"/><mass value="3.6"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.028" iyz="0" izz="0.026"/></inertial>
    <visual><geometry><mesh filename="package://arm7_description/meshes/link2.dae"/></geometry></visual>
  </link>
  <joint name="arm7_joint3" type="revolute">
    <parent link="arm7_link2"/>
    <child link="arm7_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="2.2" effort="87"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <link name="arm7_link3">
    <inertial><origin xyz="0.04 0.03 -0.07" rpy="0.1 -0.2 0.3"/><mass value="2.4"/>
      <inertia ixx="0.037" ixy="0" ixz="0" iyy="0.036" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><mesh filename="package://arm7_description/meshes/link3.dae"/></geometry></visual>
  </link>
  <joint name="arm7_joint4" type="revolute">
    <parent link="arm7_link3"/>
    <child link="arm7_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.07" upper="-0.07" velocity="2.2" effort="87"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <link name="arm7_link4">
    <inertial><origin xyz="-0.04 0.05 0.03" rpy="0.1 -0.2 0.3"/><mass value="2.4"/>
      <inertia ixx="0.026" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.028"/></inertial>
    <visual><geometry><mesh filename="package://arm7_description/meshes/link4.dae"/></geometry></visual>
  </link>
  <joint name="arm7_joint5" type="revolute">
    <parent link="arm7_link4"/>
    <child link="arm7_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="2.6" effort="12"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <link name="arm7_link5">
    <inertial><origin xyz="0 0.04 -0.11" rpy="0.1 -0.2 0.3"/><mass value="3.5"/>
      <inertia ixx="0.036" ixy="0" ixz="0" iyy="0.029" iyz="0" izz="0.008"/></inertial>
    <visual><geometry><mesh filename="package://arm7_description/meshes/link5.dae"/></geometry></visual>
  </link>
  <joint name="arm7_joint6" type="revolute">
    <parent link="arm7_link5"/>
    <child link="arm7_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.02" upper="3.75" velocity="2.6" effort="12"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <link name="arm7_link6">
    <inertial><origin xyz="0.05 -0.01 0.01" rpy="0.1 -0.2 0.3"/><mass value="1.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.005"/></inertial>
    <visual><geometry><mesh filename="package://arm7_description/meshes/link6.dae"/></geometry></visual>
  </link>
  <joint name="arm7_joint7" type="revolute">
    <parent link="arm7_link6"/>
    <child link="arm7_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="2.6" effort="12"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <link name="arm7_link7">
    <inertial><origin xyz="0.01 0.01 0.08" rpy="0.1 -0.2 0.3"/><mass value="0.45"/>
      <inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="0.001"/></inertial>
    <visual><geometry><mesh filename="package://arm7_description/meshes/link7.dae"/></geometry></visual>
  </link>
  <joint name="arm7_flange_joint" type="fixed">
    <parent link="arm7_link7"/>
    <child link="arm7_flange"/>
    <origin xyz="0 0 0.107" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <link name="arm7_flange">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.3"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0002"/></inertial>
  </link>
</robot>
