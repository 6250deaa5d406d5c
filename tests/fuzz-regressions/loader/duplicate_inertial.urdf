<?xml version="1.0"?>
<!-- flexjoint reference robot: a horizontal two-axis SCARA (the seed thesis's two axes). -->
<robot name="scara2">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="300" velocity="3"/>
  </joint>
  <link name="link1">
    <inertial><mass value="1"/></inertial><inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="12.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.18" iyz="0" izz="0.18"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="150" velocity="4"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.06"/>
    </inertial>
  </link>
  <joint name="payload_mount" type="fixed">
    <parent link="link2"/>
    <child link="payload"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
  <link name="payload">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
</robot>
