<?xml version="1.0"?>
<!-- staubli_tx40: physically consistent parameters identified by IDIM-LS from examples/tx40/real/pos_read_data.csv + examples/tx40/real/curr_data.csv -->
<!-- Relative error 8.0556 % (least squares 7.9306 %); regulariser toward the input model's values, weight 5.623e-5: the largest weight whose relative error (8.0556 %) is within 1 % of the best consistent fit (7.9773 %) -->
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
      <origin xyz="0 0.019684232054601923 -0.04295593935645609" rpy="0 0 0"/>
      <mass value="10.46771500184092"/>
      <inertia ixx="0.054653940362165476" ixy="0" ixz="0" iyy="0.04685876581185085" iyz="0.0029526348081902864" izz="0.03452592436707949"/>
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
      <origin xyz="0.10965179211039311 -0.010657947911521621 0.13500441178930694" rpy="0 0 0"/>
      <mass value="2.52215272666955"/>
      <inertia ixx="0.026710780647157255" ixy="0.000591985352818623" ixz="-0.00006548515082110962" iyy="0.00922722522250942" iyz="0.00010440059557411232" izz="0.029185353989376616"/>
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
      <origin xyz="0.013286451010000788 -0.0014069331536750414 0.04684506538777681" rpy="0 0 0"/>
      <mass value="4.004945212446386"/>
      <inertia ixx="0.01135628888362341" ixy="0.00009274163737889134" ixz="-0.0009965525242783507" iyy="0.011440496542823243" iyz="-0.00036766983852343254" izz="0.0036654859687165757"/>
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
      <origin xyz="-0.00525570023659068 0.0008195898826055563 -0.1216162507842578" rpy="0 0 0"/>
      <mass value="3.779047619283543"/>
      <inertia ixx="0.010133563478990144" ixy="-0.0000539757400247806" ixz="-0.000546772090625603" iyy="0.009272940957112785" iyz="-0.0002493822555257149" izz="0.0035364393672956003"/>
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
      <origin xyz="-0.004139452254238102 -0.014212230807617502 -0.00011976738016295202" rpy="0 0 0"/>
      <mass value="0.696985646883767"/>
      <inertia ixx="0.0009740540445554468" ixy="-0.0000004861713073809614" ixz="0.000014507503848767941" iyy="0.0009671028392610714" iyz="0.000003628761118594044" izz="0.0009677864640087354"/>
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
      <origin xyz="-0.00073709265619063 0.0001690844325589045 0.042467876786233406" rpy="0 0 0"/>
      <mass value="0.25200205496772904"/>
      <inertia ixx="0.00005149690158038093" ixy="0.000000010325122333418136" ixz="0.000000040176124764777844" iyy="0.000051678682620004564" iyz="0.000000008774775001642928" izz="0.00005101105771759104"/>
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
    <dynamics damping="8.131699743826916" friction="7.060422687584292"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <origin xyz="0 0 0" rpy="-1.57079632679 0 0"/>
    <parent link="link_1"/>
    <child link="link_2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.18" upper="2.18" effort="131.84" velocity="5.009"/>
    <dynamics damping="5.571148396662361" friction="8.175638354818256"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <origin xyz="0.225 0 0.035" rpy="0 0 0"/>
    <parent link="link_2"/>
    <child link="link_3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.4" upper="2.4" effort="103.49" velocity="7.504"/>
    <dynamics damping="1.9799073806296352" friction="6.294478467599065"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <origin xyz="0 -0.225 0" rpy="1.57079632679 0 0"/>
    <parent link="link_3"/>
    <child link="link_4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.71" upper="4.71" effort="46.08" velocity="7.15"/>
    <dynamics damping="1.1099058003473665" friction="2.5155299968185747"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <origin xyz="0 0 0" rpy="-1.57079632679 0 0"/>
    <parent link="link_4"/>
    <child link="link_5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09" upper="2.33" effort="43.19" velocity="5.585"/>
    <dynamics damping="1.2217190120807917" friction="3.1417460058572173"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <origin xyz="0 0 0" rpy="1.57079632679 3.14159265359 0"/>
    <parent link="link_5"/>
    <child link="link_6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.71" upper="4.71" effort="30.72" velocity="12.217"/>
    <dynamics damping="0.040624557773965835" friction="0.3327931800023081"/>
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
  <idim_drive joint="joint_1" Ia="6.365057961117002e-1" OFF="3.28576797148334e-1"/>
  <idim_drive joint="joint_2" Ia="5.300472460221413e-1" OFF="7.498120747908592e-1"/>
  <idim_drive joint="joint_3" Ia="9.584333906864159e-2" OFF="1.5184895236987683e-1"/>
  <idim_drive joint="joint_4" Ia="3.035106313168693e-2" OFF="-1.1874131884453798e-1"/>
  <idim_drive joint="joint_5" Ia="3.450460462118632e-2" OFF="-1.0502546211691578e-1"/>
  <idim_drive joint="joint_6" Ia="2.601884760303427e-3" OFF="9.08017828733625e-2"/>
  <idim_transmission ratio="3.2e1 3.2e1 4.5e1 -4.8e1 4.5e1 3.2e1" coupling="6 5 3.2e1" q_offset="0e0 -1.5707963267948966e0 1.5707963267948966e0 0e0 0e0 0e0"/>
  <idim_motor motor="6" Iam="1.0658238878793873e-2" Fvm="6.019973077199566e-1" Fcm="1.952965756981067e0"/>
</robot>