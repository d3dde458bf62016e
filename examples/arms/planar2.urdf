<?xml version="1.0"?>
<!-- A 2-link planar arm written by hand (ctilc examples): revolute joints about y in the
     vertical plane, uniform rods of 2 cm radius, no armature, no actuators (effort limits only). -->
<robot name="planar2">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.2 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0002" iyy="0.0133333" izz="0.0133333" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="3"/>
    <dynamics damping="0.05" friction="0.02"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00016" iyy="0.006" izz="0.006" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.4 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="3"/>
    <dynamics damping="0.05" friction="0.02"/>
  </joint>
  <link name="tool0"/>
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool0"/>
    <origin xyz="0.3 0 0"/>
  </joint>
</robot>
