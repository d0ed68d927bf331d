<?xml version="1.0"?>
<!-- A light three-joint wrist module of a lab exoskeleton: small geared joints whose
     description carries the vendor's joint damping and Coulomb friction. The distal joints'
     effective inertia is ~1e-4 kg·m², so dt·(damping + friction/coulomb_velocity)/inertia is
     ~100–200 at dt = 1 ms: an explicit RK4 step of the plant diverges there.
     Written for exo's tests (masses and limits of the size of published wrist modules). -->
<robot name="lab_friction_wrist">
  <link name="forearm_mount">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="wrist_pronation" type="revolute">
    <parent link="forearm_mount"/>
    <child link="pronation_link"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.4" upper="1.4" velocity="6.0" effort="4.0"/>
    <dynamics damping="0.5" friction="1"/>
  </joint>
  <link name="pronation_link">
    <inertial>
      <origin xyz="0.01 0 0.03" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.00008" ixy="0" ixz="0" iyy="0.00008" iyz="0" izz="0.00004"/>
    </inertial>
  </link>
  <joint name="wrist_flexion" type="revolute">
    <parent link="pronation_link"/>
    <child link="flexion_link"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" velocity="8.0" effort="3.0"/>
    <dynamics damping="0.5" friction="1"/>
  </joint>
  <link name="flexion_link">
    <inertial>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="0.00003" ixy="0" ixz="0" iyy="0.00003" iyz="0" izz="0.00002"/>
    </inertial>
  </link>
  <joint name="wrist_deviation" type="revolute">
    <parent link="flexion_link"/>
    <child link="hand_link"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.4" velocity="8.0" effort="2.0"/>
    <dynamics damping="0.5" friction="1"/>
  </joint>
  <link name="hand_link">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.00003" ixy="0" ixz="0" iyy="0.00003" iyz="0" izz="0.00002"/>
    </inertial>
  </link>
</robot>
