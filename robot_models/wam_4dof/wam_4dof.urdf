<?xml version="1.0"?>
<!--
  wam_4dof: Barrett WAM, 4-DoF configuration (no wrist; blank forearm).
  Kinematics: standard DH table of the Barrett wiki page "WAM Kinematics, Joint
  Ranges, Conversion Factors"; masses, CoMs and inertia tensors: Barrett document
  AC-02 "WAM Arm Inertial Specifications" (as restated in robot-data/wam4dof.md).
  See README.md for provenance, assumptions and checks.

  Frame layout (standard DH, A_i = Rot_z(q_i) Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i)):
    base_link            = DH frame 0 (origin at the shoulder centre, z up)
    wam_j<i>  (revolute) = Rot_z(q_i), axis z of DH frame i-1, origin identity
    wam_j<i>_rot         = DH frame i-1 rotated by q_i (massless, no offset yet)
    wam_dh<i> (fixed)    = Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i)
                           as origin xyz="a_i 0 d_i" rpy="alpha_i 0 0"
    wam_link<i>          = exactly DH frame i; carries link i's AC-02 inertial data
                           (CoM and inertia tensor are given in DH frame i)
    wam_tool_joint (fixed, Trans_z(0.35)) -> tool
  Gravity is not part of the file; the base frame is z up, use (0, 0, -9.81).
-->
<robot name="wam_4dof">

  <material name="grey"><color rgba="0.55 0.55 0.58 1.0"/></material>
  <material name="dark"><color rgba="0.25 0.25 0.28 1.0"/></material>
  <material name="red"><color rgba="0.8 0.1 0.1 1.0"/></material>

  <!-- DH frame 0. The base housing hangs below the shoulder centre (visual only). -->
  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.2"/></geometry>
      <material name="dark"/>
    </visual>
  </link>

  <!-- ============================ joint 1 ============================ -->
  <joint name="wam_j1" type="revolute">
    <parent link="base_link"/>
    <child link="wam_j1_rot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" velocity="2.0" effort="50.0"/>
  </joint>

  <link name="wam_j1_rot"/>

  <!-- a1 = 0, alpha1 = -pi/2, d1 = 0 -->
  <joint name="wam_dh1" type="fixed">
    <parent link="wam_j1_rot"/>
    <child link="wam_link1"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
  </joint>

  <!-- DH frame 1 (shoulder housing, rotates with q1) -->
  <link name="wam_link1">
    <inertial>
      <origin xyz="-0.00443422 0.12189039 -0.00066489" rpy="0 0 0"/>
      <mass value="10.76768767"/>
      <inertia ixx="0.29486350" ixy="-0.00795023" ixz="-0.00009311"
               iyy="0.11350017" iyz="-0.00018711" izz="0.25065343"/>
    </inertial>
    <visual>
      <!-- housing below the shoulder: along +y1 (= -z0 at q = 0) -->
      <origin xyz="0 0.1 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.2"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- ============================ joint 2 ============================ -->
  <joint name="wam_j2" type="revolute">
    <parent link="wam_link1"/>
    <child link="wam_j2_rot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" velocity="2.0" effort="50.0"/>
  </joint>

  <link name="wam_j2_rot">
    <visual>
      <!-- shoulder pitch drum along the joint-2 axis -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.16"/></geometry>
      <material name="dark"/>
    </visual>
  </link>

  <!-- a2 = 0, alpha2 = +pi/2, d2 = 0 -->
  <joint name="wam_dh2" type="fixed">
    <parent link="wam_j2_rot"/>
    <child link="wam_link2"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>

  <!-- DH frame 2 (shoulder pitch link) -->
  <link name="wam_link2">
    <inertial>
      <origin xyz="-0.00236983 0.03105614 0.01542114" rpy="0 0 0"/>
      <mass value="3.87493756"/>
      <inertia ixx="0.02606840" ixy="-0.00001346" ixz="-0.00011701"
               iyy="0.01472202" iyz="0.00003659" izz="0.01934814"/>
    </inertial>
    <visual>
      <!-- short stub along z2 (the joint-3 axis, i.e. the upper-arm direction) -->
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- ============================ joint 3 ============================ -->
  <joint name="wam_j3" type="revolute">
    <parent link="wam_link2"/>
    <child link="wam_j3_rot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" velocity="2.5" effort="50.0"/>
  </joint>

  <link name="wam_j3_rot"/>

  <!-- a3 = 0.045, alpha3 = -pi/2, d3 = 0.55 -->
  <joint name="wam_dh3" type="fixed">
    <parent link="wam_j3_rot"/>
    <child link="wam_link3"/>
    <origin xyz="0.045 0 0.55" rpy="-1.5707963267948966 0 0"/>
  </joint>

  <!-- DH frame 3 (upper arm; origin at the elbow, +y3 points back to the shoulder) -->
  <link name="wam_link3">
    <inertial>
      <origin xyz="-0.03825858 0.20750770 0.00003309" rpy="0 0 0"/>
      <mass value="1.80228141"/>
      <inertia ixx="0.13671601" ixy="-0.01680434" ixz="0.00000510"
               iyy="0.00588354" iyz="-0.00000530" izz="0.13951371"/>
    </inertial>
    <visual>
      <!-- upper-arm tube from the shoulder (-0.045, 0.55, 0) to the elbow, along y3 -->
      <origin xyz="-0.045 0.275 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.55"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <!-- elbow drum along the joint-4 axis (z3) -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.12"/></geometry>
      <material name="dark"/>
    </visual>
  </link>

  <!-- ============================ joint 4 ============================ -->
  <joint name="wam_j4" type="revolute">
    <parent link="wam_link3"/>
    <child link="wam_j4_rot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.9" upper="3.1" velocity="2.5" effort="50.0"/>
  </joint>

  <link name="wam_j4_rot"/>

  <!-- a4 = -0.045, alpha4 = +pi/2, d4 = 0 -->
  <joint name="wam_dh4" type="fixed">
    <parent link="wam_j4_rot"/>
    <child link="wam_link4"/>
    <origin xyz="-0.045 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>

  <!-- DH frame 4 (elbow + blank forearm; z4 along the forearm) -->
  <link name="wam_link4">
    <inertial>
      <origin xyz="0.01095471 -0.00002567 0.14053900" rpy="0 0 0"/>
      <mass value="1.06513649"/>
      <inertia ixx="0.03952350" ixy="0.00000189" ixz="0.00003117"
               iyy="0.04008214" iyz="0.00000131" izz="0.00210299"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.35"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- ============================ tool ============================ -->
  <!-- tool row of the 4-DoF table: a = 0, alpha = 0, d = 0.35, theta = 0 -->
  <joint name="wam_tool_joint" type="fixed">
    <parent link="wam_link4"/>
    <child link="tool"/>
    <origin xyz="0 0 0.35" rpy="0 0 0"/>
  </joint>

  <link name="tool">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="red"/>
    </visual>
  </link>

</robot>
