<?xml version="1.0"?>
<robot xmlns:exo="https://github.com/exo-rehab/exo/urdf" name="exo_arm">
  <link name="base_link" />
  <joint name="SR" type="revolute">
    <parent link="base_link" />
    <child link="SR_link" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="-1.0 0.0 0.0" />
    <limit lower="-0.52" upper="2.09" velocity="3.0" effort="60.0" />
    <dynamics damping="0.1" friction="0.15" />
    <exo:friction coulomb_velocity="0.05" />
  </joint>
  <link name="SR_link">
    <inertial>
      <origin xyz="0.0 -0.06 0.04" rpy="0.0 0.0 0.0" />
      <mass value="0.6" />
      <inertia ixx="0.000384" ixy="0.0" ixz="0.0" iyy="0.000384" iyz="0.0" izz="0.000384" />
    </inertial>
  </link>
  <joint name="SP" type="revolute">
    <parent link="SR_link" />
    <child link="SP_link" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 -1.0 0.0" />
    <limit lower="-0.87" upper="2.79" velocity="3.0" effort="60.0" />
    <dynamics damping="0.1" friction="0.15" />
    <exo:friction coulomb_velocity="0.05" />
  </joint>
  <link name="SP_link">
    <inertial>
      <origin xyz="0.0 -0.018561484918793503 -0.15532282173751383" rpy="0.0 0.0 0.0" />
      <mass value="3.2325" />
      <inertia ixx="0.023621082086541626" ixy="0.0" ixz="0.0" iyy="0.020290287796761994" iyz="0.0008246823427344607" izz="0.006194461087727147" />
    </inertial>
  </link>
  <joint name="EP" type="revolute">
    <parent link="SP_link" />
    <child link="EP_link" />
    <origin xyz="0.0 0.0 -0.28315623205054563" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 -1.0 0.0" />
    <limit lower="0.0" upper="2.53" velocity="4.0" effort="30.0" />
    <dynamics damping="0.05" friction="0.1" />
    <exo:friction coulomb_velocity="0.05" />
  </joint>
  <link name="EP_link">
    <inertial>
      <origin xyz="0.0 -0.015880893300248142 -0.12820213165047323" rpy="0.0 0.0 0.0" />
      <mass value="2.0149999999999997" />
      <inertia ixx="0.012547893531464252" ixy="0.0" ixz="0.0" iyy="0.011247848072714754" iyz="-0.00022217279809812397" izz="0.002231403859936886" />
    </inertial>
  </link>
  <joint name="WY" type="revolute">
    <parent link="EP_link" />
    <child link="WY_link" />
    <origin xyz="0.0 0.0 -0.2702900631820792" rpy="0.0 0.0 0.0" />
    <axis xyz="-1.0 0.0 0.0" />
    <limit lower="-0.61" upper="0.35" velocity="4.0" effort="10.0" />
    <dynamics damping="0.02" friction="0.02" />
    <exo:friction coulomb_velocity="0.05" />
  </joint>
  <link name="WY_link">
    <inertial>
      <origin xyz="0.0 0.0 -0.057182690612542005" rpy="0.0 0.0 0.0" />
      <mass value="0.7575000000000001" />
      <inertia ixx="0.0016092307119531075" ixy="0.0" ixz="0.0" iyy="0.001158551350865213" iyz="0.0" izz="0.0006602973131295547" />
    </inertial>
  </link>
  <exo:gravity xyz="0.0 0.0 -9.81" />
</robot>
