<?xml version="1.0"?>
<!-- Horizontal 3-link arm (axes along z, gravity along the axes: none in the plane).
     Joint origins are yawed and offset along and across the axis; inertial frames sit off
     the link line, yawed and tilted; a tool is fixed to link 3 (merged into it). -->
<robot name="scara3">
  <link name="world"/>
  <link name="pedestal">
    <inertial>
      <origin xyz="0 0 0.2"/>
      <mass value="5.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.05"/>
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0.2 0.03 0.02" rpy="0 0 0.2"/>
      <mass value="2.0"/>
      <inertia ixx="0.004" ixy="0.0003" ixz="0.0002" iyy="0.03" iyz="0.0001" izz="0.031"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.15 -0.02 -0.01" rpy="0.1 0.05 -0.3"/>
      <mass value="1.1"/>
      <inertia ixx="0.002" ixy="0" ixz="0.0001" iyy="0.012" iyz="0" izz="0.0125"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.08 0.01 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0027"/>
    </inertial>
  </link>
  <link name="tool">
    <inertial>
      <origin xyz="0.03 0 -0.02" rpy="0 0 0.5"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <link name="tool_tip"/>
  <joint name="anchor" type="fixed">
    <parent link="world"/>
    <child link="pedestal"/>
    <origin xyz="0.1 -0.2 0"/>
  </joint>
  <joint name="j1" type="revolute">
    <parent link="pedestal"/>
    <child link="link1"/>
    <origin xyz="0 0 0.4" rpy="0 0 0.7"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="30" velocity="5"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.4 0.05 0.06" rpy="0 0 -0.4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="5"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.3 -0.04 -0.03" rpy="0 0 0.25"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="5"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="link3"/>
    <child link="tool"/>
    <origin xyz="0.16 0 0" rpy="0 0 0.3"/>
  </joint>
  <joint name="tip_frame" type="fixed">
    <parent link="tool"/>
    <child link="tool_tip"/>
    <origin xyz="0.05 0 0"/>
  </joint>
</robot>
