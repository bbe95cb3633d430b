<?xml version="1.0"?>
<!-- staubli_tx40: physically consistent parameters identified by IDIM-LS from real/pos_read_data.csv + real/curr_data.csv -->
<!-- Relative error 8.0796 % (least squares 7.9543 %); regulariser toward the input model's values, weight 5.623e-5: the largest weight whose relative error (8.0796 %) is within 1 % of the best consistent fit (8.0010 %) -->
<!-- Set by the prior (the input model), not by the data: XX1, XY1, XZ1, YY1, YZ1, ZZ1, MX1, MY1, MZ1, M1, XX2, XY2, XZ2, YY2, YZ2, ZZ2, MX2, MY2, MZ2, M2, XX3, XY3, XZ3, YY3, YZ3, ZZ3, MY3, MZ3, XX4, XY4, XZ4, YY4, YZ4, ZZ4, XX5, XY5, XZ5, YY5, YZ5, ZZ5, MX5, MY5, MZ5, M5, XX6, XY6, XZ6, YY6, YZ6, ZZ6, MX6, MY6, MZ6, M6, Ia6, Fv6, Fc6 -->
<robot name="staubli_tx40">
  <link name="base_link">
    <inertial>
      <origin xyz="-0.008 -0.033 0.167" rpy="0 0 0"/>
      <mass value="4.2"/>
      <inertia ixx="0.012" ixy="0" ixz="-0.001" iyy="0.012" iyz="0" izz="0.007"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://staubli_tx40_description/meshes/base_link.stl"/>
      </geometry>
      <material name="yellow"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://staubli_tx40_description/meshes/base_link.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="0 0.019684521178222208 -0.04295597969928682" rpy="0 0 0"/>
      <mass value="10.467744471839264"/>
      <inertia ixx="0.054654257221481914" ixy="0" ixz="0" iyy="0.046858895856600205" iyz="0.0029526781767333313" izz="0.03452635916829607"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://staubli_tx40_description/meshes/link_1.stl"/>
      </geometry>
      <material name="yellow"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://staubli_tx40_description/meshes/link_1.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0.1096654318536602 -0.01048870768434024 0.1350146849993751" rpy="0 0 0"/>
      <mass value="2.510210398119443"/>
      <inertia ixx="0.026634769496654817" ixy="0.0006229391626348911" ixz="-0.00006626754769106097" iyy="0.009234331061277593" iyz="0.00011429143198182215" izz="0.02911625211286543"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://staubli_tx40_description/meshes/link_2.stl"/>
      </geometry>
      <material name="yellow"/>
    </visual>
    <collision>
      <origin xyz="0 -0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://staubli_tx40_description/meshes/link_2.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="link_3">
    <inertial>
      <origin xyz="0.01327743537289215 -0.0014163227945832634 0.04686847862299949" rpy="0 0 0"/>
      <mass value="4.003380486722625"/>
      <inertia ixx="0.01135458320362705" ixy="0.00009267760107307859" ixz="-0.0009959451968155823" iyy="0.011438862013975155" iyz="-0.0003658483252230862" izz="0.003664962647340177"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://staubli_tx40_description/meshes/link_3.stl"/>
      </geometry>
      <material name="yellow"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://staubli_tx40_description/meshes/link_3.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="link_4">
    <inertial>
      <origin xyz="-0.0052876073680106685 0.0008322190752378929 -0.12163871343054648" rpy="0 0 0"/>
      <mass value="3.7795931517644448"/>
      <inertia ixx="0.010137203731238727" ixy="-0.000054612203523878575" ixz="-0.0005478985929723667" iyy="0.00927391774079308" iyz="-0.0002567504576278198" izz="0.003540543312993302"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://staubli_tx40_description/meshes/link_4.stl"/>
      </geometry>
      <material name="yellow"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://staubli_tx40_description/meshes/link_4.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="link_5">
    <inertial>
      <origin xyz="-0.004160037231680745 -0.01424154492015377 -0.00009274957484219742" rpy="0 0 0"/>
      <mass value="0.6973985970179349"/>
      <inertia ixx="0.0009743103666289678" ixy="-0.0000005735750218673505" ixz="0.000014578809728958926" iyy="0.0009672475124599863" iyz="0.0000035969736863120762" izz="0.0009678937647689499"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://staubli_tx40_description/meshes/link_5.stl"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://staubli_tx40_description/meshes/link_5.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="link_6">
    <inertial>
      <origin xyz="-0.0007330539602086109 0.0001707589536143199 0.042469726900969604" rpy="0 0 0"/>
      <mass value="0.2522540771418187"/>
      <inertia ixx="0.00005149697645203446" ixy="0.000000010386700293172135" ixz="0.00000004009296169272221" iyy="0.000051679247552168656" iyz="0.000000008795447664598912" izz="0.000051011063041987236"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://staubli_tx40_description/meshes/link_6.stl"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://staubli_tx40_description/meshes/link_6.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="tool0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="joint_1" type="revolute">
    <origin xyz="0 0 0.32" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link_1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="131.84" velocity="5.009"/>
    <dynamics damping="8.13538034152878" friction="7.047426982826965"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <origin xyz="0 0 0" rpy="-1.57079632679 0 0"/>
    <parent link="link_1"/>
    <child link="link_2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.18" upper="2.18" effort="131.84" velocity="5.009"/>
    <dynamics damping="5.581239245568819" friction="8.145966430473583"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <origin xyz="0.225 0 0.035" rpy="0 0 0"/>
    <parent link="link_2"/>
    <child link="link_3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.4" upper="2.4" effort="103.49" velocity="7.504"/>
    <dynamics damping="1.9841125522175045" friction="6.276641535437795"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <origin xyz="0 -0.225 0" rpy="1.57079632679 0 0"/>
    <parent link="link_3"/>
    <child link="link_4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.71" upper="4.71" effort="46.08" velocity="7.15"/>
    <dynamics damping="1.111302072851549" friction="2.5092653369129616"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <origin xyz="0 0 0" rpy="-1.57079632679 0 0"/>
    <parent link="link_4"/>
    <child link="link_5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09" upper="2.33" effort="43.19" velocity="5.585"/>
    <dynamics damping="1.221451419048609" friction="3.142727921141517"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <origin xyz="0 0 0" rpy="1.57079632679 3.14159265359 0"/>
    <parent link="link_5"/>
    <child link="link_6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.71" upper="4.71" effort="30.72" velocity="12.217"/>
    <dynamics damping="0.04129341005753109" friction="0.3281680940609512"/>
  </joint>
  <joint name="joint_6-tool0" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="link_6"/>
    <child link="tool0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0" effort="0" velocity="0"/>
  </joint>
  <material name="yellow">
    <color rgba="1 0.502 0 1"/>
  </material>
  <material name="grey">
    <color rgba="0.741 0.765 0.78 1"/>
  </material>
  <idim_drive joint="joint_1" Ia="6.368263894952707e-1" OFF="3.3168280657803845e-1"/>
  <idim_drive joint="joint_2" Ia="5.304785410231493e-1" OFF="7.421856146468887e-1"/>
  <idim_drive joint="joint_3" Ia="9.574025011129458e-2" OFF="1.498198156805414e-1"/>
  <idim_drive joint="joint_4" Ia="3.0342615712590223e-2" OFF="-1.2029821920776503e-1"/>
  <idim_drive joint="joint_5" Ia="3.450241191076608e-2" OFF="-1.0502195258638834e-1"/>
  <idim_drive joint="joint_6" Ia="2.6448285700771635e-3" OFF="9.072161159004952e-2"/>
  <idim_transmission ratio="3.2e1 3.2e1 4.5e1 -4.8e1 4.5e1 3.2e1" coupling="6 5 3.2e1" q_offset="0e0 -1.5707963267948966e0 1.5707963267948966e0 0e0 0e0 0e0"/>
  <idim_motor motor="6" Iam="1.0661005048883997e-2" Fvm="6.019309850336012e-1" Fcm="1.9537220726086422e0"/>
</robot>