<?xml version="1.0"?>
<!-- Test robot for smcgen: a fixed-base tree (a waist carrying two 3-joint arms and a head),
     with fixed joints in the middle of the tree (a massive bracket, a massless frame), several
     children per link, and the arms' joints interleaved in the file. -->
<robot name="tree_test">
  <link name="world"/>
  <link name="pedestal">
    <inertial><mass value="10"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <link name="waist">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="4"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.04"/>
    </inertial>
  </link>
  <link name="bracket">
    <inertial>
      <origin xyz="0.01 0.0 0.02" rpy="0.2 0.1 0"/>
      <mass value="1.2"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.005"/>
    </inertial>
  </link>
  <link name="shoulder_frame"/>
  <link name="l1"><inertial><origin xyz="0 0.05 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.01"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.15 0 0"/><mass value="1.0"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.1 0 0" rpy="0 0 0.3"/><mass value="0.5"/><inertia ixx="0.0005" ixy="0.0001" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial></link>
  <link name="r1"><inertial><origin xyz="0 -0.05 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.01"/></inertial></link>
  <link name="r2"><inertial><origin xyz="0.15 0 0"/><mass value="1.0"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/></inertial></link>
  <link name="r3"><inertial><origin xyz="0.1 0 0"/><mass value="0.6"/><inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial></link>
  <link name="head"><inertial><origin xyz="0 0 0.08"/><mass value="2.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.008"/></inertial></link>
  <joint name="pedestal_fix" type="fixed">
    <parent link="world"/><child link="pedestal"/><origin xyz="0 0 0.5"/>
  </joint>
  <joint name="waist_yaw" type="revolute">
    <parent link="pedestal"/><child link="waist"/><origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="2" effort="100"/>
  </joint>
  <joint name="bracket_fix" type="fixed">
    <parent link="waist"/><child link="bracket"/><origin xyz="0 0 0.3" rpy="0 0 0.1"/>
  </joint>
  <joint name="shoulder_frame_fix" type="fixed">
    <parent link="bracket"/><child link="shoulder_frame"/><origin xyz="0 0 0.05" rpy="0.1 0 0"/>
  </joint>
  <joint name="l_shoulder" type="revolute">
    <parent link="shoulder_frame"/><child link="l1"/><origin xyz="0 0.2 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" velocity="2" effort="60"/>
  </joint>
  <joint name="r_shoulder" type="revolute">
    <parent link="shoulder_frame"/><child link="r1"/><origin xyz="0 -0.2 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" velocity="2" effort="60"/>
  </joint>
  <joint name="l_elbow" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="0 0.1 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" velocity="2" effort="40"/>
  </joint>
  <joint name="r_elbow" type="revolute">
    <parent link="r1"/><child link="r2"/><origin xyz="0 -0.1 0"/><axis xyz="-1 0 0"/>
    <limit lower="-3" upper="3" velocity="2" effort="40"/>
  </joint>
  <joint name="l_wrist" type="continuous">
    <parent link="l2"/><child link="l3"/><origin xyz="0.3 0 0" rpy="0 0.2 0"/><axis xyz="0 0 1"/>
    <limit velocity="4" effort="10"/>
  </joint>
  <joint name="r_wrist" type="revolute">
    <parent link="r2"/><child link="r3"/><origin xyz="0.3 0 0"/><axis xyz="0.3 0.4 0.866"/>
    <limit lower="-3" upper="3" velocity="4" effort="10"/>
  </joint>
  <joint name="neck" type="revolute">
    <parent link="bracket"/><child link="head"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" velocity="2" effort="20"/>
  </joint>
</robot>
