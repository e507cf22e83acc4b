<?xml version="1.0"?>
<!--
  puma560_3dof: the first three joints of the PUMA 560, wrist locked at q4 = q5 = q6 = 0
  and its mass lumped onto link 3. WRITTEN BY generate_urdf.py (do not edit by hand).
  Kinematics: standard DH table of Corke's Robotics Toolbox mdl_puma560; inertial data:
  Armstrong, Khatib & Burdick (ICRA 1986) in the standard-DH link frames (mdl_puma560).
  Frame layout as wam_4dof: puma_j<i> = Rot_z(q_i); puma_dh<i> (fixed) = Trans_z(d_i)
  Trans_x(a_i) Rot_x(alpha_i); puma_link<i> = exactly DH frame i. Base = DH frame 0 at
  the shoulder, z up; gravity (0, 0, -9.81). Tool = wrist centre (0.4318 m along z3).
  No rotor inertia here: give robot.armature_kgm2 (README) in a scenario.
-->
<robot name="puma560_3dof">
  <material name="grey"><color rgba="0.6 0.6 0.62 1.0"/></material>
  <material name="dark"><color rgba="0.25 0.25 0.28 1.0"/></material>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.35" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.6"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="puma_j1" type="revolute">
    <parent link="base_link"/>
    <child link="puma_j1_rot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.792526803190927" upper="2.792526803190927" velocity="4.0" effort="97.6"/>
  </joint>
  <link name="puma_j1_rot"/>
  <!-- d1 = 0.0, a1 = 0.0, alpha1 = 1.570796 -->
  <joint name="puma_dh1" type="fixed">
    <parent link="puma_j1_rot"/>
    <child link="puma_link1"/>
    <origin xyz="0.0 0 0.0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="puma_link1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.175" ixy="0.0" ixz="0.0"
               iyy="0.35" iyz="0.0" izz="0.175"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.25"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="puma_j2" type="revolute">
    <parent link="puma_link1"/>
    <child link="puma_j2_rot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="3.9269908169872414" velocity="4.0" effort="186.4"/>
  </joint>
  <link name="puma_j2_rot"/>
  <!-- d2 = 0.0, a2 = 0.4318, alpha2 = 0.000000 -->
  <joint name="puma_dh2" type="fixed">
    <parent link="puma_j2_rot"/>
    <child link="puma_link2"/>
    <origin xyz="0.4318 0 0.0" rpy="0.0 0 0"/>
  </joint>
  <link name="puma_link2">
    <inertial>
      <origin xyz="-0.3638 0.006 0.2275" rpy="0 0 0"/>
      <mass value="17.4"/>
      <inertia ixx="0.13" ixy="0.0" ixz="0.0"
               iyy="0.524" iyz="0.0" izz="0.539"/>
    </inertial>
    <visual>
      <origin xyz="-0.2159 0 0.12" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.4318"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="puma_j3" type="revolute">
    <parent link="puma_link2"/>
    <child link="puma_j3_rot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.9269908169872414" upper="0.7853981633974483" velocity="4.0" effort="89.4"/>
  </joint>
  <link name="puma_j3_rot"/>
  <!-- d3 = 0.15005, a3 = 0.0203, alpha3 = -1.570796 -->
  <joint name="puma_dh3" type="fixed">
    <parent link="puma_j3_rot"/>
    <child link="puma_link3"/>
    <origin xyz="0.0203 0 0.15005" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="puma_link3">
    <!-- links 3-6 lumped at q4 = q5 = q6 = 0 (generate_urdf.lumped_link3) -->
    <inertial>
      <origin xyz="-0.016105785123966942 -0.011186776859504132 0.147803305785124" rpy="0 0 0"/>
      <mass value="6.05"/>
      <inertia ixx="0.2091942588760331" ixy="-0.0002838644628099174" ixz="-0.007581154115702479"
               iyy="0.22950577623140497" iyz="-0.005265727735537191" izz="0.01474585123966942"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.2159" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.4318"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="puma_tool_joint" type="fixed">
    <parent link="puma_link3"/>
    <child link="tool"/>
    <origin xyz="0 0 0.4318" rpy="0 0 0"/>
  </joint>
  <link name="tool">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
</robot>
