<?xml version="1.0"?>
<!-- Meka T2 torso + A2 7-DOF right arm + S2 head, with a SwissRanger SR4000 on the trunk and a
     simple two-finger hand at the palm, written for celltwin from the facts in
     shared/reference/robots_and_sensors.md §2. Joint names, origins, axes and limits are those
     of meka_description uta.urdf (T2R3 + A2R3 right + S2R1); the arm keeps its link names
     (upper … handmount_RIGHT, palm). Torso j2 is a mechanical slave of j1 (mimic, ratio 1).
     The torso joints, continuous in uta.urdf with limits attached, are revolute here so the
     limits hold. Geometry: boxes enveloping each link's collision mesh (+5 mm); the pan plate
     sits on a 1 m pedestal, as uta.urdf places it 1 m above the world. Link masses are
     uta.urdf's (the 1000 kg pan-plate placeholder replaced by 8 kg); inertias are those of
     our envelope boxes. The SR4000 (65 × 65 × 68 mm, 470 g) looks forward and 55° down. -->
<robot name="meka">
  <material name="silver"><color rgba="0.75 0.75 0.78 1"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>
  <material name="pad"><color rgba="0.2 0.2 0.25 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="60"/>
      <inertia ixx="5.6125" ixy="0" ixz="0" iyy="5.6125" iyz="0" izz="1.225"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><box size="0.35 0.35 1"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><box size="0.35 0.35 1"/></geometry>
    </collision>
  </link>
  <link name="panplate">
    <inertial>
      <origin xyz="-0.0625 0 0.0515" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.035179" ixy="0" ixz="0" iyy="0.078929" iyz="0" izz="0.097083"/>
    </inertial>
    <visual>
      <origin xyz="-0.0625 0 0.0515" rpy="0 0 0"/>
      <geometry><box size="0.325 0.2 0.113"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.0625 0 0.0515" rpy="0 0 0"/>
      <geometry><box size="0.325 0.2 0.113"/></geometry>
    </collision>
  </link>
  <link name="torso">
    <inertial>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <mass value="4.411"/>
      <inertia ixx="0.027034" ixy="0" ixz="0" iyy="0.018929" iyz="0" izz="0.033538"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <geometry><box size="0.186 0.238 0.13"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <geometry><box size="0.186 0.238 0.13"/></geometry>
    </collision>
  </link>
  <link name="mid">
    <inertial>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <mass value="4.934"/>
      <inertia ixx="0.054355" ixy="0" ixz="0" iyy="0.034979" iyz="0" izz="0.03202"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><box size="0.124 0.25 0.264"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><box size="0.124 0.25 0.264"/></geometry>
    </collision>
  </link>
  <link name="upper">
    <inertial>
      <origin xyz="0 0 0.123" rpy="0 0 0"/>
      <mass value="6.534"/>
      <inertia ixx="0.098091" ixy="0" ixz="0" iyy="0.083036" iyz="0" izz="0.041556"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.123" rpy="0 0 0"/>
      <geometry><box size="0.156 0.228 0.358"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.123" rpy="0 0 0"/>
      <geometry><box size="0.156 0.228 0.358"/></geometry>
    </collision>
  </link>
  <joint name="base_joint" type="fixed">
    <origin xyz="0 0 1" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="panplate"/>
  </joint>
  <joint name="m3joint_mt3_j0" type="revolute">
    <origin xyz="0 0 0.1678" rpy="0 0 0"/>
    <parent link="panplate"/>
    <child link="torso"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" velocity="0.436332312999" effort="25" acceleration="1"/>
    <dynamics damping="2" friction="0"/>
  </joint>
  <joint name="m3joint_mt3_j1" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="torso"/>
    <child link="mid"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.205835230801" upper="0.930146870379" velocity="0.174532925199" effort="200" acceleration="0.5"/>
    <dynamics damping="5" friction="0"/>
  </joint>
  <joint name="m3joint_slave_mt3_j2" type="revolute">
    <origin xyz="0 0 0.1397" rpy="0 0 0"/>
    <parent link="mid"/>
    <child link="upper"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.205835230801" upper="0.930146870379" velocity="0.174532925199" effort="200" acceleration="0.5"/>
    <dynamics damping="5" friction="0"/>
    <mimic joint="m3joint_mt3_j1" multiplier="1" offset="0"/>
  </joint>
  <!-- A2R3 right arm -->
  <link name="shoulderupper_RIGHT">
    <inertial>
      <origin xyz="-0.011 0.029 0" rpy="0 0 0"/>
      <mass value="2.031"/>
      <inertia ixx="0.004306" ixy="0" ixz="0" iyy="0.005416" iyz="0" izz="0.007556"/>
    </inertial>
    <visual>
      <origin xyz="-0.011 0.029 0" rpy="0 0 0"/>
      <geometry><box size="0.16 0.138 0.08"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.011 0.029 0" rpy="0 0 0"/>
      <geometry><box size="0.16 0.138 0.08"/></geometry>
    </collision>
  </link>
  <link name="shoulderpitch_RIGHT">
    <inertial>
      <origin xyz="0 -0.018 -0.02" rpy="0 0 0"/>
      <mass value="0.566"/>
      <inertia ixx="0.001314" ixy="0" ixz="0" iyy="0.001132" iyz="0" izz="0.001088"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.018 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.098 0.116 0.12"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0 -0.018 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.098 0.116 0.12"/></geometry>
    </collision>
  </link>
  <link name="bicep_RIGHT">
    <inertial>
      <origin xyz="-0.015 -0.0065 0.0925" rpy="0 0 0"/>
      <mass value="2.296"/>
      <inertia ixx="0.015312" ixy="0" ixz="0" iyy="0.015752" iyz="0" izz="0.00419"/>
    </inertial>
    <visual>
      <origin xyz="-0.015 -0.0065 0.0925" rpy="0 0 0"/>
      <geometry><box size="0.11 0.099 0.265"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.015 -0.0065 0.0925" rpy="0 0 0"/>
      <geometry><box size="0.11 0.099 0.265"/></geometry>
    </collision>
  </link>
  <link name="elbowclevis_RIGHT">
    <inertial>
      <origin xyz="0.0005 -0.0075 -0.01" rpy="0 0 0"/>
      <mass value="0.223"/>
      <inertia ixx="0.000423" ixy="0" ixz="0" iyy="0.000326" iyz="0" izz="0.000378"/>
    </inertial>
    <visual>
      <origin xyz="0.0005 -0.0075 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.087 0.113 0.1"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.0005 -0.0075 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.087 0.113 0.1"/></geometry>
    </collision>
  </link>
  <link name="wrist_RIGHT">
    <inertial>
      <origin xyz="-0.0015 0 0.104" rpy="0 0 0"/>
      <mass value="1.468"/>
      <inertia ixx="0.009737" ixy="0" ixz="0" iyy="0.00976" iyz="0" izz="0.002185"/>
    </inertial>
    <visual>
      <origin xyz="-0.0015 0 0.104" rpy="0 0 0"/>
      <geometry><box size="0.095 0.094 0.266"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.0015 0 0.104" rpy="0 0 0"/>
      <geometry><box size="0.095 0.094 0.266"/></geometry>
    </collision>
  </link>
  <link name="w_differential_RIGHT">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.278"/>
      <inertia ixx="0.000042" ixy="0" ixz="0" iyy="0.000042" iyz="0" izz="0.000042"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.03"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.03"/></geometry>
    </collision>
  </link>
  <link name="handmount_RIGHT">
    <inertial>
      <origin xyz="0 0 -0.013" rpy="0 0 0"/>
      <mass value="0.093"/>
      <inertia ixx="0.000064" ixy="0" ixz="0" iyy="0.000092" iyz="0" izz="0.000067"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.013" rpy="0 0 0"/>
      <geometry><box size="0.078 0.05 0.076"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.013" rpy="0 0 0"/>
      <geometry><box size="0.078 0.05 0.076"/></geometry>
    </collision>
  </link>
  <link name="palm">
    <inertial>
      <origin xyz="0.001 -0.0005 -0.056" rpy="0 0 0"/>
      <mass value="0.663"/>
      <inertia ixx="0.001455" ixy="0" ixz="0" iyy="0.001093" iyz="0" izz="0.000903"/>
    </inertial>
    <visual>
      <origin xyz="0.001 -0.0005 -0.056" rpy="0 0 0"/>
      <geometry><box size="0.07 0.107 0.122"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.001 -0.0005 -0.056" rpy="0 0 0"/>
      <geometry><box size="0.07 0.107 0.122"/></geometry>
    </collision>
  </link>
  <joint name="m3joint_ma10_j0" type="revolute">
    <origin xyz="0 -0.18465 0.2337" rpy="0 0 0"/>
    <parent link="upper"/>
    <child link="shoulderupper_RIGHT"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.3962634016" upper="3.49065850399" velocity="0.523598775598" effort="40" acceleration="2"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <joint name="m3joint_ma10_j1" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="shoulderupper_RIGHT"/>
    <child link="shoulderpitch_RIGHT"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.418879020479" upper="2.61799387799" velocity="0.523598775598" effort="40" acceleration="2"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <joint name="m3joint_ma10_j2" type="revolute">
    <origin xyz="0 -0.03175 -0.27857" rpy="0 0 0"/>
    <parent link="shoulderpitch_RIGHT"/>
    <child link="bicep_RIGHT"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.4835298642" upper="1.4835298642" velocity="0.872664625997" effort="20" acceleration="3"/>
    <dynamics damping="0.3" friction="0"/>
  </joint>
  <joint name="m3joint_ma10_j3" type="revolute">
    <origin xyz="0.00502 0 0" rpy="0 0 0"/>
    <parent link="bicep_RIGHT"/>
    <child link="elbowclevis_RIGHT"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.00486908464063" upper="2.31810267927" velocity="0.872664625997" effort="20" acceleration="3"/>
    <dynamics damping="0.3" friction="0"/>
  </joint>
  <joint name="m3joint_ma10_j4" type="revolute">
    <origin xyz="0 0 -0.27747" rpy="0 0 0"/>
    <parent link="elbowclevis_RIGHT"/>
    <child link="wrist_RIGHT"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.862192650485" upper="4.00378530407" velocity="2.61799387799" effort="4" acceleration="8"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>
  <joint name="m3joint_ma10_j5" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="wrist_RIGHT"/>
    <child link="w_differential_RIGHT"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.02677719895" upper="1.02677719895" velocity="0.698131700798" effort="8" acceleration="3"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>
  <joint name="m3joint_ma10_j6" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="w_differential_RIGHT"/>
    <child link="handmount_RIGHT"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.0471975512" upper="1.0471975512" velocity="0.698131700798" effort="8" acceleration="3"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>
  <joint name="palm_joint" type="fixed">
    <origin xyz="0 0 -0.04414" rpy="0 0 0"/>
    <parent link="handmount_RIGHT"/>
    <child link="palm"/>
  </joint>
  <!-- Simple hand: two fingers below the palm sliding along ±y, 0–100 mm opening. -->
  <link name="hand_finger_left">
    <inertial>
      <origin xyz="0 0.006 -0.035" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000021" ixy="0" ixz="0" iyy="0.000022" iyz="0" izz="0.000002"/>
    </inertial>
    <visual>
      <origin xyz="0 0.006 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.07"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0 0.006 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.07"/></geometry>
    </collision>
  </link>
  <gazebo reference="hand_finger_left">
    <mu1>1</mu1>
    <mu2>1</mu2>
  </gazebo>
  <link name="hand_finger_right">
    <inertial>
      <origin xyz="0 -0.006 -0.035" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000021" ixy="0" ixz="0" iyy="0.000022" iyz="0" izz="0.000002"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.006 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.07"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0 -0.006 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.07"/></geometry>
    </collision>
  </link>
  <gazebo reference="hand_finger_right">
    <mu1>1</mu1>
    <mu2>1</mu2>
  </gazebo>
  <!-- between the finger pads, 15 mm above their tips -->
  <link name="hand_tcp"/>
  <joint name="hand_finger_left_joint" type="prismatic">
    <origin xyz="0 0 -0.117" rpy="0 0 0"/>
    <parent link="palm"/>
    <child link="hand_finger_left"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.05" velocity="0.1" effort="20" acceleration="1"/>
    <dynamics damping="1" friction="0"/>
  </joint>
  <joint name="hand_finger_right_joint" type="prismatic">
    <origin xyz="0 0 -0.117" rpy="0 0 0"/>
    <parent link="palm"/>
    <child link="hand_finger_right"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.05" velocity="0.1" effort="20" acceleration="1"/>
    <dynamics damping="1" friction="0"/>
    <mimic joint="hand_finger_left_joint" multiplier="1" offset="0"/>
  </joint>
  <joint name="palm-hand_tcp" type="fixed">
    <origin xyz="0 0 -0.172" rpy="0 0 0"/>
    <parent link="palm"/>
    <child link="hand_tcp"/>
  </joint>
  <!-- S2R1 head -->
  <link name="neck_tilt">
    <inertial>
      <origin xyz="-0.002 0 0.035" rpy="0 0 0"/>
      <mass value="0.94"/>
      <inertia ixx="0.002077" ixy="0" ixz="0" iyy="0.002101" iyz="0" izz="0.000929"/>
    </inertial>
    <visual>
      <origin xyz="-0.002 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.078 0.076 0.144"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-0.002 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.078 0.076 0.144"/></geometry>
    </collision>
  </link>
  <link name="neck_roll">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.409"/>
      <inertia ixx="0.000061" ixy="0" ixz="0" iyy="0.000061" iyz="0" izz="0.000061"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.03"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.03"/></geometry>
    </collision>
  </link>
  <link name="neck_yaw">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.496"/>
      <inertia ixx="0.000074" ixy="0" ixz="0" iyy="0.000074" iyz="0" izz="0.000074"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.03"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.03"/></geometry>
    </collision>
  </link>
  <link name="head_shell">
    <inertial>
      <origin xyz="0.018 0.001 0.033" rpy="0 0 0"/>
      <mass value="3.178"/>
      <inertia ixx="0.043378" ixy="0" ixz="0" iyy="0.046285" iyz="0" izz="0.049315"/>
    </inertial>
    <visual>
      <origin xyz="0.018 0.001 0.033" rpy="0 0 0"/>
      <geometry><box size="0.314 0.296 0.276"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.018 0.001 0.033" rpy="0 0 0"/>
      <geometry><box size="0.314 0.296 0.276"/></geometry>
    </collision>
  </link>
  <link name="eye_tilt">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000003" ixy="0" ixz="0" iyy="0.000003" iyz="0" izz="0.000003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.02"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.02"/></geometry>
    </collision>
  </link>
  <link name="right_eye">
    <inertial>
      <origin xyz="0.008 0 0.0015" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000028" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.00002"/>
    </inertial>
    <visual>
      <origin xyz="0.008 0 0.0015" rpy="0 0 0"/>
      <geometry><box size="0.038 0.058 0.057"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.008 0 0.0015" rpy="0 0 0"/>
      <geometry><box size="0.038 0.058 0.057"/></geometry>
    </collision>
  </link>
  <link name="left_eye">
    <inertial>
      <origin xyz="0.008 0 0.0015" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000028" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.00002"/>
    </inertial>
    <visual>
      <origin xyz="0.008 0 0.0015" rpy="0 0 0"/>
      <geometry><box size="0.038 0.058 0.057"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.008 0 0.0015" rpy="0 0 0"/>
      <geometry><box size="0.038 0.058 0.057"/></geometry>
    </collision>
  </link>
  <joint name="m3joint_ms2_j0" type="revolute">
    <origin xyz="0 0 0.31155" rpy="0 0 0"/>
    <parent link="upper"/>
    <child link="neck_tilt"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.698131700798" upper="0.261799387799" velocity="0.349065850399" effort="100" acceleration="1"/>
    <dynamics damping="1" friction="0"/>
  </joint>
  <joint name="m3joint_ms2_j1" type="revolute">
    <origin xyz="0 0 0.13849" rpy="0 0 0"/>
    <parent link="neck_tilt"/>
    <child link="neck_roll"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.41230297742" upper="1.41214589779" velocity="1.308996939" effort="100" acceleration="4"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <joint name="m3joint_ms2_j2" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="neck_roll"/>
    <child link="neck_yaw"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.260752190248" upper="0.260752190248" velocity="0.872664625997" effort="100" acceleration="3"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <joint name="m3joint_ms2_j3" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="neck_yaw"/>
    <child link="head_shell"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.123429684701" upper="0.647028460299" velocity="0.872664625997" effort="100" acceleration="3"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <joint name="m3joint_ms2_j4" type="revolute">
    <origin xyz="0.12508 0 0" rpy="0 0 0"/>
    <parent link="head_shell"/>
    <child link="eye_tilt"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.610690705273" upper="0.610690705273" velocity="27.9252680319" effort="100" acceleration="100"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="m3joint_ms2_j5" type="revolute">
    <origin xyz="0 -0.053 0" rpy="0 0 0"/>
    <parent link="eye_tilt"/>
    <child link="right_eye"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.597077137107" upper="0.597129496985" velocity="27.9252680319" effort="100" acceleration="100"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="m3joint_ms2_j6" type="revolute">
    <origin xyz="0 0.053 0" rpy="0 0 0"/>
    <parent link="eye_tilt"/>
    <child link="left_eye"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6129596333" upper="0.613046899763" velocity="27.9252680319" effort="100" acceleration="100"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <!-- SwissRanger SR4000 on the front of the trunk; the optical frame follows the OpenCV
       convention (z along the optical axis, x right, y down). -->
  <link name="sr4000_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.47"/>
      <inertia ixx="0.000331" ixy="0" ixz="0" iyy="0.000347" iyz="0" izz="0.000347"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.068 0.065 0.065"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.068 0.065 0.065"/></geometry>
    </collision>
  </link>
  <link name="sr4000_optical_frame"/>
  <joint name="upper-sr4000" type="fixed">
    <origin xyz="0.115 0 0.25" rpy="0 0.959931 0"/>
    <parent link="upper"/>
    <child link="sr4000_link"/>
  </joint>
  <joint name="sr4000-optical" type="fixed">
    <origin xyz="0.034 0 0" rpy="-1.570796 0 -1.570796"/>
    <parent link="sr4000_link"/>
    <child link="sr4000_optical_frame"/>
  </joint>
</robot>
