<?xml version="1.0"?>
<!-- A made-up 7-joint tree for testing the URDF reader against Pinocchio: joint axes along
     z, y, -y, x, an unaligned prismatic axis, -z and an unaligned revolute axis; rotated
     origins and inertial frames; a continuous joint; fixed joints whose child links carry
     inertia (merged into their parents); a branch (link_2 has two movable children). -->
<robot name="yarm">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.04"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link_1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="150" velocity="2.5"/>
    <dynamics damping="4.0" friction="2.5"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0.01 -0.02 0.06" rpy="0.1 0.2 -0.3"/>
      <mass value="4.2"/>
      <inertia ixx="0.031" ixy="0.0012" ixz="-0.0008" iyy="0.027" iyz="0.0015" izz="0.018"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <origin xyz="0.05 0 0.1" rpy="1.5707963267948966 0 0"/>
    <parent link="link_1"/>
    <child link="link_2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="150" velocity="2.5"/>
    <dynamics damping="3.0" friction="1.5"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="0.15 0.01 -0.02" rpy="0 0.3 0.1"/>
      <mass value="3.1"/>
      <inertia ixx="0.012" ixy="-0.0009" ixz="0.0011" iyy="0.041" iyz="0.0004" izz="0.038"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <origin xyz="0.3 0.02 0" rpy="0.1 -0.2 0.3"/>
    <parent link="link_2"/>
    <child link="link_3"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="3.0"/>
  </joint>
  <link name="link_3">
    <inertial>
      <origin xyz="0.1 0.0 0.01" rpy="-0.2 0 0.4"/>
      <mass value="2.2"/>
      <inertia ixx="0.006" ixy="0.0004" ixz="-0.0003" iyy="0.019" iyz="0.0006" izz="0.017"/>
    </inertial>
  </link>
  <joint name="j3_cover" type="fixed">
    <origin xyz="0.1 0 0.02" rpy="0 0.5 0"/>
    <parent link="link_3"/>
    <child link="cover_3"/>
  </joint>
  <link name="cover_3">
    <inertial>
      <origin xyz="0.02 0.01 0" rpy="0.3 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0009" ixy="0" ixz="0.0001" iyy="0.0007" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="j4" type="continuous">
    <origin xyz="0.25 0 0.03" rpy="0 1.5707963267948966 0"/>
    <parent link="link_3"/>
    <child link="link_4"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="0.5" friction="0.8"/>
  </joint>
  <link name="link_4">
    <inertial>
      <origin xyz="0.03 0.01 -0.01" rpy="0 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.0021" ixy="0.0001" ixz="0" iyy="0.0033" iyz="-0.0002" izz="0.0029"/>
    </inertial>
  </link>
  <joint name="j5" type="prismatic">
    <origin xyz="0 0.1 0" rpy="0 0 0.4"/>
    <parent link="link_4"/>
    <child link="link_5"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-0.1" upper="0.2" effort="80" velocity="0.5"/>
    <dynamics damping="20.0" friction="5.0"/>
  </joint>
  <link name="link_5">
    <inertial>
      <origin xyz="0.0 0.02 0.04" rpy="0.2 0.1 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0011" ixy="0" ixz="0.0001" iyy="0.0012" iyz="0" izz="0.0006"/>
    </inertial>
  </link>
  <joint name="j6" type="revolute">
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <parent link="link_5"/>
    <child link="link_6"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.0" upper="3.0" effort="20" velocity="4.0"/>
  </joint>
  <link name="link_6">
    <inertial>
      <origin xyz="0.0 0.0 0.03" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="j6_tool" type="fixed">
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <parent link="link_6"/>
    <child link="tool0"/>
  </joint>
  <link name="tool0"/>
  <joint name="j7" type="revolute">
    <origin xyz="0 0.1 0.05" rpy="0 0 1.0"/>
    <parent link="link_2"/>
    <child link="link_7"/>
    <axis xyz="0.3 0.4 0.8660254037844386"/>
    <limit lower="-1.5" upper="1.5" effort="30" velocity="2.0"/>
  </joint>
  <link name="link_7">
    <inertial>
      <origin xyz="0.05 0.0 0.02" rpy="0 0 0.2"/>
      <mass value="0.7"/>
      <inertia ixx="0.0008" ixy="0.0001" ixz="0" iyy="0.0015" iyz="0" izz="0.0012"/>
    </inertial>
  </link>
</robot>
