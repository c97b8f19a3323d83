<?xml version="1.0"?>
<!--
  planar3: the 3-DoF planar arm of the paper, Sec. 4.5.
  Three revolute joints about z; link lengths 0.35, 0.35, 0.05 m along each link's x axis;
  base at the world origin; the frame `ee` at the tip of link 3 with its x axis along link 3.
  Joint limits and their reasons: README.md beside this file.
  Link bodies: aluminium tubes (links 1-2, radius 0.02 m) and a small box gripper (link 3).
  Inertias: solid cylinder / box formulas about each link's centre of mass.
-->
<robot name="planar3">
  <material name="grey"><color rgba="0.6 0.6 0.6 1.0"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1.0"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1.0"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.04"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="20.0" velocity="2.0"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="1.0e-4" ixy="0" ixz="0" iyy="5.15e-3" iyz="0" izz="5.15e-3"/>
    </inertial>
    <visual>
      <origin xyz="0.175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.35"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.35"/></geometry>
    </collision>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="10.0" velocity="2.0"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="1.0e-4" ixy="0" ixz="0" iyy="5.15e-3" iyz="0" izz="5.15e-3"/>
    </inertial>
    <visual>
      <origin xyz="0.175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.35"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.35"/></geometry>
    </collision>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" effort="5.0" velocity="3.0"/>
  </joint>

  <!-- link 3 is the gripper: a 0.05 x 0.04 x 0.04 m box from the wrist to the tip -->
  <link name="link3">
    <inertial>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="5.33e-5" ixy="0" ixz="0" iyy="6.83e-5" iyz="0" izz="6.83e-5"/>
    </inertial>
    <visual>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.04 0.04"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.04 0.04"/></geometry>
    </collision>
  </link>

  <joint name="ee_joint" type="fixed">
    <parent link="link3"/>
    <child link="ee"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
  </joint>

  <link name="ee"/>
</robot>
