<?xml version="1.0"?>
<!-- A 3-link planar arm written by hand (ctilc examples): revolute joints about y in the
     vertical plane, uniform rods of 2 cm radius, no armature, no actuators (effort limits only). -->
<robot name="planar3">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.175 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0002" iyy="0.0102083" izz="0.0102083" ixy="0" ixz="0" iyz="0"/>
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
    <origin xyz="0.35 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="3"/>
    <dynamics damping="0.05" friction="0.02"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.1 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0001" iyy="0.00166667" izz="0.00166667" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="3"/>
    <dynamics damping="0.05" friction="0.02"/>
  </joint>
  <link name="tool0"/>
  <joint name="tool_joint" type="fixed">
    <parent link="link3"/>
    <child link="tool0"/>
    <origin xyz="0.2 0 0"/>
  </joint>
</robot>
