<?xml version="1.0"?>
<!--
  Universal Robots UR5 from UR's published DH parameters and link masses / centres of
  mass (given in the DH frames). Each DH step Rz(theta) Tz(d) Tx(a) Rx(alpha) is a
  revolute joint about z followed by a fixed joint xyz="a 0 d" rpy="alpha 0 0", so each
  link frame below is UR's DH frame. Inertia tensors are not published by UR: they are
  cylinder approximations.
-->
<robot name="ur5">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.00443" ixy="0" ixz="0" iyy="0.00443" iyz="0" izz="0.0072"/>
    </inertial>
  </link>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_rot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="150" velocity="3.15"/>
  </joint>
  <link name="shoulder_rot"/>
  <joint name="dh1" type="fixed">
    <parent link="shoulder_rot"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 -0.02561 0.00193" rpy="0 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.0102" ixy="0" ixz="0" iyy="0.0067" iyz="0" izz="0.0102"/>
    </inertial>
  </link>

  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_rot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="150" velocity="3.15"/>
  </joint>
  <link name="upper_arm_rot"/>
  <joint name="dh2" type="fixed">
    <parent link="upper_arm_rot"/><child link="upper_arm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="0.2125 0 0.11336" rpy="0 0 0"/>
      <mass value="8.393"/>
      <inertia ixx="0.0151" ixy="0" ixz="0" iyy="0.1339" iyz="0" izz="0.1339"/>
    </inertial>
  </link>

  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_rot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="150" velocity="3.15"/>
  </joint>
  <link name="forearm_rot"/>
  <joint name="dh3" type="fixed">
    <parent link="forearm_rot"/><child link="forearm_link"/>
    <origin xyz="-0.39225 0 0" rpy="0 0 0"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="0.15 0 0.0265" rpy="0 0 0"/>
      <mass value="2.33"/>
      <inertia ixx="0.0041" ixy="0" ixz="0" iyy="0.0312" iyz="0" izz="0.0312"/>
    </inertial>
  </link>

  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_rot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_1_rot"/>
  <joint name="dh4" type="fixed">
    <parent link="wrist_1_rot"/><child link="wrist_1_link"/>
    <origin xyz="0 0 0.10915" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 -0.0018 0.01634" rpy="0 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0026" ixy="0" ixz="0" iyy="0.0022" iyz="0" izz="0.0026"/>
    </inertial>
  </link>

  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_rot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_2_rot"/>
  <joint name="dh5" type="fixed">
    <parent link="wrist_2_rot"/><child link="wrist_2_link"/>
    <origin xyz="0 0 0.09465" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0.0018 0.01634" rpy="0 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0026" ixy="0" ixz="0" iyy="0.0022" iyz="0" izz="0.0026"/>
    </inertial>
  </link>

  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_rot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_3_rot"/>
  <joint name="dh6" type="fixed">
    <parent link="wrist_3_rot"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.0823" rpy="0 0 0"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 -0.001159" rpy="0 0 0"/>
      <mass value="0.1879"/>
      <inertia ixx="0.000085" ixy="0" ixz="0" iyy="0.000085" iyz="0" izz="0.000132"/>
    </inertial>
  </link>
</robot>
