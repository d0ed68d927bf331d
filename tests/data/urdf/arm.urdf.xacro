<?xml version="1.0"?>
<!-- A xacro description (macros; not URDF until expanded). Written for exo's tests. -->
<robot name="xacro_arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="link_length" value="0.3"/>
  <xacro:macro name="segment" params="name parent">
    <joint name="${name}_joint" type="revolute">
      <parent link="${parent}"/>
      <child link="${name}"/>
      <origin xyz="0 0 ${link_length}"/>
      <axis xyz="0 1 0"/>
      <limit lower="-1" upper="1" velocity="2" effort="10"/>
    </joint>
    <link name="${name}">
      <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    </link>
  </xacro:macro>
  <link name="base_link"/>
  <xacro:segment name="upper" parent="base_link"/>
  <xacro:segment name="lower" parent="upper"/>
</robot>
