<?xml version="1.0"?>
<!-- A test robot with every kind of <mimic>: a 2R arm (yaw, pitch), a lift, and a gripper whose
     second finger follows the first with multiplier -1.3 (its own sin and cos), a fingertip that
     mimics that mimic (a chain), a wrist plate that follows the pitch with multiplier -1 and an
     offset (its master's sin and cos), and a prismatic follower of the lift. -->
<robot name="mimic_gripper">
  <link name="base"/>
  <joint name="yaw" type="revolute">
    <parent link="base"/>
    <child link="column"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
  </joint>
  <link name="column">
    <inertial>
      <origin xyz="0.01 0.02 0.15" rpy="0.1 -0.2 0.3"/>
      <mass value="3.0"/>
      <inertia ixx="0.05" ixy="0.001" ixz="-0.002" iyy="0.06" iyz="0.0005" izz="0.02"/>
    </inertial>
  </link>
  <joint name="pitch" type="revolute">
    <parent link="column"/>
    <child link="arm"/>
    <origin xyz="0 0 0.3" rpy="0.2 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
  </joint>
  <link name="arm">
    <inertial>
      <origin xyz="0.2 0.01 0" rpy="0.1 -0.2 0.3"/>
      <mass value="2.0"/>
      <inertia ixx="0.004" ixy="0.0002" ixz="0.0001" iyy="0.03" iyz="-0.0003" izz="0.03"/>
    </inertial>
  </link>
  <joint name="wrist_plate" type="revolute">
    <parent link="arm"/>
    <child link="plate"/>
    <origin xyz="0.4 0 0" rpy="0 0 0.1"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <mimic joint="pitch" multiplier="-1" offset="0.25"/>
  </joint>
  <link name="plate">
    <inertial>
      <origin xyz="0.02 0 0.01" rpy="0.1 -0.2 0.3"/>
      <mass value="0.4"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0001" iyy="0.0012" iyz="0.0" izz="0.0009"/>
    </inertial>
  </link>
  <joint name="lift" type="prismatic">
    <parent link="plate"/>
    <child link="carriage"/>
    <origin xyz="0.05 0 0" rpy="0 0.3 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.1" effort="50" velocity="1"/>
  </joint>
  <link name="carriage">
    <inertial>
      <origin xyz="0 0.01 0.02" rpy="0.1 -0.2 0.3"/>
      <mass value="0.6"/>
      <inertia ixx="0.0011" ixy="0.0001" ixz="0.0" iyy="0.0013" iyz="0.0" izz="0.0008"/>
    </inertial>
  </link>
  <joint name="lift_follow" type="prismatic">
    <parent link="carriage"/>
    <child link="slide"/>
    <origin xyz="0.02 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="0.1" effort="50" velocity="1"/>
    <mimic joint="lift" multiplier="-0.5" offset="0.01"/>
  </joint>
  <link name="slide">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0.1 -0.2 0.3"/>
      <mass value="0.2"/>
      <inertia ixx="0.0003" ixy="0.0" ixz="0.0" iyy="0.0004" iyz="1e-05" izz="0.0002"/>
    </inertial>
  </link>
  <joint name="finger" type="revolute">
    <parent link="carriage"/>
    <child link="finger_link"/>
    <origin xyz="0.03 0.02 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
  </joint>
  <link name="finger_link">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0.1 -0.2 0.3"/>
      <mass value="0.1"/>
      <inertia ixx="5e-05" ixy="0.0" ixz="0.0" iyy="0.0002" iyz="0.0" izz="0.0002"/>
    </inertial>
  </link>
  <joint name="finger_mirror" type="revolute">
    <parent link="carriage"/>
    <child link="mirror_link"/>
    <origin xyz="0.03 -0.02 0" rpy="0 0 0"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <mimic joint="finger" multiplier="-1.3" offset="0.1"/>
  </joint>
  <link name="mirror_link">
    <inertial>
      <origin xyz="0.03 0 0.005" rpy="0.1 -0.2 0.3"/>
      <mass value="0.12"/>
      <inertia ixx="6e-05" ixy="0.0" ixz="1e-05" iyy="0.0002" iyz="0.0" izz="0.00021"/>
    </inertial>
  </link>
  <joint name="fingertip" type="revolute">
    <parent link="mirror_link"/>
    <child link="tip_link"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
    <mimic joint="finger_mirror" multiplier="0.5" offset="0.3"/>
  </joint>
  <link name="tip_link">
    <inertial>
      <origin xyz="0.02 0.003 0" rpy="0.1 -0.2 0.3"/>
      <mass value="0.05"/>
      <inertia ixx="2e-05" ixy="0.0" ixz="0.0" iyy="5e-05" iyz="0.0" izz="5e-05"/>
    </inertial>
  </link>
</robot>
