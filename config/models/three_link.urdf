<?xml version="1.0"?>
<!-- A direct-drive 3-link planar arm in a horizontal plane (joint axes vertical): the DD2lm
     (Roberts 1993: links 1 and 2 and the second motor's mass, config/dd2lm.yaml) with a third,
     light link driven by a small motor carried at the end of link 2. Links are uniform rods
     (inertia m*l^2/12 about the transverse axes; 1e-6 kg*m^2 about their own axis); the motors
     carried by the arm are point masses on fixed joints, merged into the link that carries them.
     Link 3 (0.12 m, 0.06 kg) and motor 3 (0.10 kg) are assumed, not from the thesis.
     config/models/three_link.yaml is its bond graph, written by dd2lm bondgraph from-urdf with the
     motors of config/models/three_link_motors.yaml (docs/bondgraph.md). -->
<robot name="three_link">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.17 0 0"/>
      <mass value="0.36"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.003468" iyz="0" izz="0.003468"/>
    </inertial>
  </link>
  <link name="motor2">
    <inertial>
      <mass value="0.56"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.1775 0 0"/>
      <mass value="0.33"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.0034656875" iyz="0" izz="0.0034656875"/>
    </inertial>
  </link>
  <link name="motor3">
    <inertial>
      <mass value="0.10"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.06 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.000072" iyz="0" izz="0.000072"/>
    </inertial>
  </link>
  <link name="tip"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="2.3" velocity="10"/>
  </joint>
  <joint name="motor2_mount" type="fixed">
    <parent link="link1"/>
    <child link="motor2"/>
    <origin xyz="0.34 0 0"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.34 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="0.44" velocity="10"/>
  </joint>
  <joint name="motor3_mount" type="fixed">
    <parent link="link2"/>
    <child link="motor3"/>
    <origin xyz="0.355 0 0"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.355 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="0.2" velocity="10"/>
  </joint>
  <joint name="tip_frame" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="0.12 0 0"/>
  </joint>
</robot>
