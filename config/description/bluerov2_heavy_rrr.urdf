<?xml version="1.0"?>
<!--
  UVMS rigid-body and kinematic description: BlueROV2 Heavy + 3-joint anthropomorphic (RRR) arm.
  Frames follow Fossen/Antonelli: the vehicle body frame base_link is FSD (x forward, y starboard,
  z down), located at the centre of origin CO = CG. The world frame is NED; gravity is +z there.
  The hydrodynamic part (added mass, damping, volumes, centres of buoyancy, thrusters) is in
  bluerov2_heavy_rrr.yaml beside this file.

  Sources (MATH.md 1.1, 2.3): vehicle mass/inertia from von Benzon et al. 2022 (BlueROV2 Heavy);
  arm DH [a, alpha, d, theta] = [0, pi/2, l1, q1], [l2, 0, 0, q2], [l3, 0, 0, q3] with
  l1 = 0.15 m, l2 = l3 = 0.50 m, mounted at [0.20, 0, 0.15] m in FSD. Links are solid cylinders:
  link1 2.0 kg r = 0.05 m, link2 3.0 kg r = 0.04 m, link3 2.5 kg r = 0.04 m, CG at mid-length.
  Joint viscous friction 0.5 N m s. Joint limits q1 [-170, 170] deg, q2 [-10, 100] deg,
  q3 [0, 150] deg; effort limits are the joint torque limits.
-->
<robot name="bluerov2_heavy_rrr">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="13.5"/>
      <inertia ixx="0.26" ixy="0" ixz="0" iyy="0.23" iyz="0" izz="0.37"/>
    </inertial>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.20 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597" upper="2.9670597" effort="30" velocity="1.0"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.0025"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.15" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.17453293" upper="1.7453293" effort="30" velocity="1.0"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.0024" ixy="0" ixz="0" iyy="0.0637" iyz="0" izz="0.0637"/>
    </inertial>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.50 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="2.6179939" effort="30" velocity="1.0"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.0530833" iyz="0" izz="0.0530833"/>
    </inertial>
  </link>

  <joint name="ee_joint" type="fixed">
    <parent link="link3"/>
    <child link="ee_link"/>
    <origin xyz="0.50 0 0" rpy="0 0 0"/>
  </joint>
  <link name="ee_link"/>
</robot>
