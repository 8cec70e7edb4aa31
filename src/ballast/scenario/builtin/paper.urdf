<?xml version="1.0"?>
<!-- The paper's robot (Huang & Sugano 1995, Tables 1-2; SPEC §2) as a URDF of point masses:
     the vehicle particle, link 1 (yaw) and link 2 (pitch); the payload is [robot.payload].
     Four sphere wheels give the support polygon |x| <= 0.3 m, |y| <= 0.2 m. -->
<robot name="paper">
  <link name="base_footprint"/>
  <link name="chassis">
    <inertial>
      <origin xyz="0 0 0.15"/>
      <mass value="80.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <collision><origin xyz="0.3 0.2 0.05"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="-0.3 0.2 0.05"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="-0.3 -0.2 0.05"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.3 -0.2 0.05"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="chassis_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="chassis"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="30.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="yaw" type="revolute">
    <parent link="chassis"/>
    <child link="link1"/>
    <origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1000" velocity="10"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.4"/>
      <mass value="50.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="pitch" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.356194490192345" upper="2.356194490192345" effort="1000" velocity="10"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0 0 0.4"/>
  </joint>
</robot>
