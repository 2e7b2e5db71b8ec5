<?xml version="1.0"?>
<!-- BAD: the URDF's link 'upper' has an inertia tensor with a negative principal moment. -->
<robot name="two_link_arm">
  <link name="base_link"/>
  <link name="upper">
    <visual><geometry><cylinder radius="0.03" length="0.3"/></geometry></visual>
    <inertial>
      <origin xyz="0 0 -0.15"/>
      <mass value="1.5"/>
      <inertia ixx="-0.0075" ixy="0" ixz="0" iyy="0.0075" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <link name="lower">
    <inertial>
      <origin xyz="0 0 -0.125"/>
      <mass value="1.0"/>
      <inertia ixx="0.0052" ixy="0" ixz="0" iyy="0.0052" iyz="0" izz="0.0002"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/><child link="upper"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" velocity="5" effort="20"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="lower"/>
    <origin xyz="0 0 -0.3"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" velocity="5" effort="20"/>
  </joint>
</robot>
