<?xml version="1.0"?>
<!-- Test robot for smcgen: prismatic joints (aligned and unaligned axes), a continuous joint,
     inertial frames with rpy, off-diagonal inertia products and a massive fixed tool. -->
<robot name="prismatic_test">
  <link name="base"/>
  <link name="carriage">
    <inertial>
      <origin xyz="0.02 -0.01 0.05" rpy="0.1 -0.2 0.3"/>
      <mass value="3.0"/>
      <inertia ixx="0.04" ixy="0.002" ixz="-0.001" iyy="0.05" iyz="0.003" izz="0.03"/>
    </inertial>
  </link>
  <link name="arm">
    <inertial>
      <origin xyz="0.2 0.0 0.01" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.021"/>
    </inertial>
  </link>
  <link name="slider">
    <inertial>
      <origin xyz="0.0 0.03 0.0" rpy="0.5 0.2 -0.4"/>
      <mass value="0.8"/>
      <inertia ixx="0.001" ixy="0.0001" ixz="0" iyy="0.0012" iyz="-0.0002" izz="0.0009"/>
    </inertial>
  </link>
  <link name="wrist">
    <inertial>
      <origin xyz="0.01 0.0 0.04" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <link name="tool">
    <inertial>
      <origin xyz="0.0 0.0 0.05" rpy="0.3 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="lift" type="prismatic">
    <parent link="base"/>
    <child link="carriage"/>
    <origin xyz="0.1 0.0 0.3" rpy="0 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.2" upper="0.5" velocity="0.5" effort="300"/>
    <dynamics damping="2.0" friction="1.0"/>
  </joint>
  <joint name="swing" type="revolute">
    <parent link="carriage"/>
    <child link="arm"/>
    <origin xyz="0.05 0.0 0.1" rpy="0.3 0.0 0.0"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-2.0" upper="2.0" velocity="2.0" effort="50"/>
  </joint>
  <joint name="extend" type="prismatic">
    <parent link="arm"/>
    <child link="slider"/>
    <origin xyz="0.3 0.0 0.0" rpy="0 0.4 0"/>
    <axis xyz="1 1 0"/>
    <limit lower="-0.1" upper="0.1" velocity="0.3" effort="100"/>
  </joint>
  <joint name="spin" type="continuous">
    <parent link="slider"/>
    <child link="wrist"/>
    <origin xyz="0.0 0.05 0.02" rpy="-0.2 0.1 0.7"/>
    <axis xyz="0 0 -1"/>
    <limit velocity="5.0" effort="10"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="wrist"/>
    <child link="tool"/>
    <origin xyz="0.0 0.02 0.08" rpy="0.0 0.5 0.0"/>
  </joint>
</robot>
