<?xml version="1.0"?>
<!-- Chain in a plane tilted 30 degrees from vertical (part of gravity in the plane) with a
     continuous wrist whose frame is rolled by pi, so its axis points against the others. -->
<robot name="tilted_wrist">
  <link name="base"/>
  <link name="arm">
    <inertial>
      <origin xyz="0.18 0 0.01"/>
      <mass value="0.9"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.011" iyz="0" izz="0.0105"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.12 0.015 0" rpy="0 0 0.6"/>
      <mass value="0.6"/>
      <inertia ixx="0.0008" ixy="0.0001" ixz="0" iyy="0.004" iyz="0" izz="0.0041"/>
    </inertial>
  </link>
  <link name="wrist">
    <inertial>
      <origin xyz="0.05 -0.01 0.02"/>
      <mass value="0.25"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.00035"/>
    </inertial>
  </link>
  <joint name="base_joint" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="0 0 0.5" rpy="1.0471975511965976 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="arm"/>
    <child link="forearm"/>
    <origin xyz="0.36 0.02 0.04" rpy="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
  <joint name="wrist_roll" type="continuous">
    <parent link="forearm"/>
    <child link="wrist"/>
    <origin xyz="0.25 0 0" rpy="3.141592653589793 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
</robot>
