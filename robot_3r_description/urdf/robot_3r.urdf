<?xml version="1.0"?>
<!--
  robot_3r: the 3R teaching arm of the ENEE467 lab 5 (plain URDF, no xacro needed).

  Geometry (metres, kilograms): a 1 m x 1 m x 0.755 m base box (the platform), a 0.35 x 0.35 x 0.2
  pedestal (link0), then three 0.05 x 0.05 beams of length 0.5, 0.5 and 0.35 (link1..link3).
  Joint spacing is 0.4 / 0.4 / 0.3 m (beam length minus the 0.05 m axle offsets), so the tool frame
  at q = 0 sits at (0, 0.10, 2.055) in world. Visual and collision boxes are identical and are
  placed by their <origin> in the link frame: the beams are centred 0.2 / 0.2 / 0.125 m above their
  joint, not on it.
-->
<robot name="robot_3r">

  <material name="grey"><color rgba="0.2 0.2 0.2 1.0"/></material>
  <material name="black"><color rgba="0.0 0.0 0.0 1.0"/></material>
  <material name="red"><color rgba="0.8 0.0 0.0 1.0"/></material>
  <material name="green"><color rgba="0.0 0.8 0.0 1.0"/></material>
  <material name="blue"><color rgba="0.0 0.0 0.8 1.0"/></material>
  <material name="orange"><color rgba="1.0 0.4235294 0.0392157 1.0"/></material>

  <link name="world"/>

  <joint name="base_joint" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.3775" rpy="0 0 0"/>
      <geometry><box size="1 1 0.755"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.3775" rpy="0 0 0"/>
      <geometry><box size="1 1 0.755"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.3775" rpy="0 0 0"/>
      <mass value="15"/>
      <inertia ixx="1.9625" ixy="0.0" ixz="0.0" iyy="1.9625" iyz="0.0" izz="2.5"/>
    </inertial>
  </link>

  <joint name="dummy_joint" type="fixed">
    <parent link="base_link"/>
    <child link="link0"/>
    <origin xyz="0 0 0.755" rpy="0 0 0"/>
  </joint>

  <link name="link0">
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.35 0.35 0.2"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.35 0.35 0.2"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="7"/>
      <!-- As in the lab: mass 7, but the inertia was computed with mass 2. -->
      <inertia ixx="0.02708" ixy="0.0" ixz="0.0" iyy="0.02708" iyz="0.0" izz="0.04083"/>
    </inertial>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="link0"/>
    <child link="link1"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="10" velocity="1.25"/>
  </joint>

  <link name="link1">
    <visual>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.5"/></geometry>
      <material name="red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.5"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.04208" ixy="0.0" ixz="0.0" iyy="0.04208" iyz="0.0" izz="0.000833"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0.05 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="10" velocity="1.25"/>
    <dynamics damping="0.7"/>
  </joint>

  <link name="link2">
    <visual>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.5"/></geometry>
      <material name="green"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.5"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.04208" ixy="0.0" ixz="0.0" iyy="0.04208" iyz="0.0" izz="0.000833"/>
    </inertial>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0.05 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="10" velocity="1.25"/>
    <dynamics damping="0.7"/>
  </joint>

  <link name="link3">
    <visual>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.35"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.35"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.02083" ixy="0.0" ixz="0.0" iyy="0.02083" iyz="0.0" izz="0.000833"/>
    </inertial>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link3"/>
    <child link="tool_link"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
  </joint>

  <link name="tool_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
  </link>

</robot>
