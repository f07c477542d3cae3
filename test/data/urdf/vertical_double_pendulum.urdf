<?xml version="1.0"?>
<!-- Double pendulum in the vertical x-z plane: both axes along y, links hanging along -z.
     Link 2's inertial frame is off the link line and pitched about the axis. -->
<robot name="double_pendulum">
  <link name="base"/>
  <link name="upper">
    <inertial>
      <origin xyz="0 0 -0.25"/>
      <mass value="1.2"/>
      <inertia ixx="0.026" ixy="0" ixz="0" iyy="0.025" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="lower">
    <inertial>
      <origin xyz="0.02 0.01 -0.18" rpy="0 0.4 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.009" ixy="0.0005" ixz="0.001" iyy="0.008" iyz="0.0002" izz="0.0007"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <origin xyz="0 0 1.0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="20" velocity="10"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/>
    <child link="lower"/>
    <origin xyz="0 0.03 -0.5"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="10" velocity="10"/>
  </joint>
</robot>
