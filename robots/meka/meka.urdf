<?xml version="1.0"?>
<!-- Meka T2 torso + A2 7-DOF right arm + S2 head, with a SwissRanger SR4000 on the trunk and a
     simple two-finger hand at the palm, written for celltwin from the facts in
     shared/reference/robots_and_sensors.md §2. Joint names, origins, axes and limits are those
     of meka_description uta.urdf (T2R3 + A2R3 right + S2R1); the arm keeps its link names
     (upper … handmount_RIGHT, palm). Torso j2 is a mechanical slave of j1 (mimic, ratio 1).
     The torso joints, continuous in uta.urdf with limits attached, are revolute here so the
     limits hold. Geometry: torso and head boxes envelope each link's collision mesh (+5 mm);
     the arm and hand carry boxes and cylinders of our own fitted to the real links' meshes
     (every vertex inside, +3 mm; see generate_urdfs.py and envelope.py); the pan plate
     sits on a 1 m pedestal, as uta.urdf places it 1 m above the world. Link masses are
     uta.urdf's (the 1000 kg pan-plate placeholder replaced by 8 kg); inertias are those of
     our envelope shapes. The SR4000 (65 × 65 × 68 mm, 470 g) looks forward and 55° down. -->
<robot name="meka">
  <material name="silver"><color rgba="0.75 0.75 0.78 1"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>
  <material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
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
      <origin xyz="-0.003695 0.028128 2.57432e-05" rpy="0 0 0"/>
      <mass value="2.031"/>
      <inertia ixx="0.003734" ixy="-0.000171682" ixz="-6.35284e-06" iyy="0.004164" iyz="-1.05973e-06" izz="0.005852"/>
    </inertial>
    <visual>
      <origin xyz="-0.074338 0.00251 -6.0536e-09" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.030291" length="0.028758"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.074338 0.00251 -6.0536e-09" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.030291" length="0.028758"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.000420014 0.007338 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.045263" length="0.132758"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.000420014 0.007338 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.045263" length="0.132758"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.057025 0.044367 -0.000383612" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.036432" length="0.017664"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.057025 0.044367 -0.000383612" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.036432" length="0.017664"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.000318455 0.050231 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.056971" length="0.07585"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.000318455 0.050231 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.056971" length="0.07585"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.058135 0.040755 0.001944" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.03544" length="0.017328"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.058135 0.040755 0.001944" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.03544" length="0.017328"/></geometry>
    </collision>
  </link>
  <link name="shoulderpitch_RIGHT">
    <inertial>
      <origin xyz="0.00012373 -0.016221 -0.02183" rpy="0 0 0"/>
      <mass value="0.566"/>
      <inertia ixx="0.000991079" ixy="2.72601e-06" ixz="-1.36381e-06" iyy="0.000949913" iyz="-0.000166846" izz="0.000877881"/>
    </inertial>
    <visual>
      <origin xyz="-3.89514e-08 -0.03175 -0.069066" rpy="0 0 0"/>
      <geometry><cylinder radius="0.042798" length="0.017727"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-3.89514e-08 -0.03175 -0.069066" rpy="0 0 0"/>
      <geometry><cylinder radius="0.042798" length="0.017727"/></geometry>
    </collision>
    <visual>
      <origin xyz="8.8836e-08 -0.061483 -0.057339" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.011452" length="0.089736"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="8.8836e-08 -0.061483 -0.057339" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.011452" length="0.089736"/></geometry>
    </collision>
    <visual>
      <origin xyz="4.21158e-07 -0.028572 -0.057339" rpy="0 0 0"/>
      <geometry><cylinder radius="0.052723" length="0.017727"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="4.21158e-07 -0.028572 -0.057339" rpy="0 0 0"/>
      <geometry><cylinder radius="0.052723" length="0.017727"/></geometry>
    </collision>
    <visual>
      <origin xyz="8.64267e-08 -0.031896 -0.041748" rpy="0 0 0"/>
      <geometry><box size="0.093587 0.081644 0.025454"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="8.64267e-08 -0.031896 -0.041748" rpy="0 0 0"/>
      <geometry><box size="0.093587 0.081644 0.025454"/></geometry>
    </collision>
    <visual>
      <origin xyz="8.3819e-08 0.011748 -0.041034" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.01373" length="0.093587"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="8.3819e-08 0.011748 -0.041034" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.01373" length="0.093587"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.021897 -0.031201 -0.028462" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.035121" length="0.049793"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.021897 -0.031201 -0.028462" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.035121" length="0.049793"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.021897 -0.031201 -0.024731" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.035745" length="0.049793"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.021897 -0.031201 -0.024731" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.035745" length="0.049793"/></geometry>
    </collision>
    <visual>
      <origin xyz="8.56817e-08 0.016645 -0.022294" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.021659" length="0.093587"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="8.56817e-08 0.016645 -0.022294" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.021659" length="0.093587"/></geometry>
    </collision>
    <visual>
      <origin xyz="8.86567e-08 -0.007658 -0.006704" rpy="0 0 0"/>
      <geometry><box size="0.093587 0.091145 0.017727"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="8.86567e-08 -0.007658 -0.006704" rpy="0 0 0"/>
      <geometry><box size="0.093587 0.091145 0.017727"/></geometry>
    </collision>
    <visual>
      <origin xyz="9.12696e-08 -0.003772 -0.000120272" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.041692" length="0.093587"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="9.12696e-08 -0.003772 -0.000120272" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.041692" length="0.093587"/></geometry>
    </collision>
  </link>
  <link name="bicep_RIGHT">
    <inertial>
      <origin xyz="-0.011907 -0.002841 0.090016" rpy="0 0 0"/>
      <mass value="2.296"/>
      <inertia ixx="0.012309" ixy="5.29234e-05" ixz="0.0004027" iyy="0.012599" iyz="-0.000324156" izz="0.003507"/>
    </inertial>
    <visual>
      <origin xyz="-0.053002 1.36071e-05 0.014674" rpy="0 0 0"/>
      <geometry><box size="0.019565 0.081229 0.025373"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.053002 1.36071e-05 0.014674" rpy="0 0 0"/>
      <geometry><box size="0.019565 0.081229 0.025373"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.055756 1.36081e-05 0.098203" rpy="0 0 0"/>
      <geometry><box size="0.025073 0.081229 0.153686"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.055756 1.36081e-05 0.098203" rpy="0 0 0"/>
      <geometry><box size="0.025073 0.081229 0.153686"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.055756 2.73567e-05 0.17789" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.014184" length="0.072249"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.055756 2.73567e-05 0.17789" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.014184" length="0.072249"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.052246 8.18353e-05 0.189105" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.011074" length="0.065338"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.052246 8.18353e-05 0.189105" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.011074" length="0.065338"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.040683 -0.002968 0.070518" rpy="0 0 0"/>
      <geometry><box size="0.017073 0.087193 0.168688"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.040683 -0.002968 0.070518" rpy="0 0 0"/>
      <geometry><box size="0.017073 0.087193 0.168688"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.040683 2.73611e-05 0.172248" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.045772" length="0.017073"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.040683 2.73611e-05 0.172248" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.045772" length="0.017073"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.003263 -0.006486 0.002316" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.041997" length="0.094229"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.003263 -0.006486 0.002316" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.041997" length="0.094229"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.00521 -0.003355 0.080655" rpy="0 0 0"/>
      <geometry><cylinder radius="0.053752" length="0.117769"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.00521 -0.003355 0.080655" rpy="0 0 0"/>
      <geometry><cylinder radius="0.053752" length="0.117769"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.010473 2.7361e-05 0.172424" rpy="0 0 0"/>
      <geometry><cylinder radius="0.047973" length="0.077769"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.010473 2.7361e-05 0.172424" rpy="0 0 0"/>
      <geometry><cylinder radius="0.047973" length="0.077769"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.005 -1.34243e-07 0.214193" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02975" length="0.017769"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.005 -1.34243e-07 0.214193" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02975" length="0.017769"/></geometry>
    </collision>
  </link>
  <link name="elbowclevis_RIGHT">
    <inertial>
      <origin xyz="1.11759e-08 -0.005864 -0.013815" rpy="0 0 0"/>
      <mass value="0.223"/>
      <inertia ixx="0.000363439" ixy="0" ixz="0" iyy="0.000258002" iyz="1.21456e-05" izz="0.000316553"/>
    </inertial>
    <visual>
      <origin xyz="2.85001e-06 -0.042957 -0.049158" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.009867" length="0.071906"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="2.85001e-06 -0.042957 -0.049158" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.009867" length="0.071906"/></geometry>
    </collision>
    <visual>
      <origin xyz="-8.08388e-06 -0.044735 -0.037916" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.010429" length="0.075124"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-8.08388e-06 -0.044735 -0.037916" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.010429" length="0.075124"/></geometry>
    </collision>
    <visual>
      <origin xyz="1.11759e-08 -0.009366 -0.04606" rpy="0 0 0"/>
      <geometry><box size="0.083 0.065291 0.02481"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="1.11759e-08 -0.009366 -0.04606" rpy="0 0 0"/>
      <geometry><box size="0.083 0.065291 0.02481"/></geometry>
    </collision>
    <visual>
      <origin xyz="1.40666e-08 0.026018 -0.050026" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.010907" length="0.075939"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="1.40666e-08 0.026018 -0.050026" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.010907" length="0.075939"/></geometry>
    </collision>
    <visual>
      <origin xyz="1.49012e-08 0.037497 -0.049673" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.011154" length="0.07585"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="1.49012e-08 0.037497 -0.049673" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.011154" length="0.07585"/></geometry>
    </collision>
    <visual>
      <origin xyz="1.49012e-08 0.038417 -0.038088" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.010753" length="0.07585"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="1.49012e-08 0.038417 -0.038088" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.010753" length="0.07585"/></geometry>
    </collision>
    <visual>
      <origin xyz="3.72529e-09 -0.006197 -0.020503" rpy="0 0 0"/>
      <geometry><box size="0.07585 0.105535 0.029585"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="3.72529e-09 -0.006197 -0.020503" rpy="0 0 0"/>
      <geometry><box size="0.07585 0.105535 0.029585"/></geometry>
    </collision>
    <visual>
      <origin xyz="3.04978e-09 -0.007517 -0.000870496" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.038794" length="0.108173"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="3.04978e-09 -0.007517 -0.000870496" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.038794" length="0.108173"/></geometry>
    </collision>
  </link>
  <link name="wrist_RIGHT">
    <inertial>
      <origin xyz="-0.003281 8.26097e-09 0.118477" rpy="0 0 0"/>
      <mass value="1.468"/>
      <inertia ixx="0.007381" ixy="0" ixz="5.82767e-05" iyy="0.007258" iyz="0" izz="0.001679"/>
    </inertial>
    <visual>
      <origin xyz="-4.2654e-09 -0.032401 -1.81637e-09" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.027144" length="0.024972"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-4.2654e-09 -0.032401 -1.81637e-09" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.027144" length="0.024972"/></geometry>
    </collision>
    <visual>
      <origin xyz="3.43775e-09 0.032401 -1.87702e-09" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.027144" length="0.024972"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="3.43775e-09 0.032401 -1.87702e-09" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.027144" length="0.024972"/></geometry>
    </collision>
    <visual>
      <origin xyz="-3.8215e-09 4.65537e-09 0.020454" rpy="0 0 0"/>
      <geometry><box size="0.043866 0.089774 0.017023"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-3.8215e-09 4.65537e-09 0.020454" rpy="0 0 0"/>
      <geometry><box size="0.043866 0.089774 0.017023"/></geometry>
    </collision>
    <visual>
      <origin xyz="7.45058e-09 5.07647e-09 0.031843" rpy="0 0 0"/>
      <geometry><box size="0.057442 0.089774 0.017756"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="7.45058e-09 5.07647e-09 0.031843" rpy="0 0 0"/>
      <geometry><box size="0.057442 0.089774 0.017756"/></geometry>
    </collision>
    <visual>
      <origin xyz="7.17284e-09 5.44019e-09 0.045599" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045706" length="0.021756"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="7.17284e-09 5.44019e-09 0.045599" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045706" length="0.021756"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.004303 8.26097e-09 0.131233" rpy="0 0 0"/>
      <geometry><cylinder radius="0.048303" length="0.161512"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.004303 8.26097e-09 0.131233" rpy="0 0 0"/>
      <geometry><cylinder radius="0.048303" length="0.161512"/></geometry>
    </collision>
    <visual>
      <origin xyz="3.29327e-08 6.73622e-09 0.214745" rpy="0 0 0"/>
      <geometry><cylinder radius="0.044" length="0.017512"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="3.29327e-08 6.73622e-09 0.214745" rpy="0 0 0"/>
      <geometry><cylinder radius="0.044" length="0.017512"/></geometry>
    </collision>
    <visual>
      <origin xyz="3.35276e-08 7.45058e-09 0.226256" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0415" length="0.017512"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="3.35276e-08 7.45058e-09 0.226256" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0415" length="0.017512"/></geometry>
    </collision>
  </link>
  <link name="w_differential_RIGHT">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.278"/>
      <inertia ixx="1.18613e-05" ixy="0" ixz="0" iyy="1.18613e-05" iyz="0" izz="1.18613e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.016 0.016 0.016"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.016 0.016 0.016"/></geometry>
    </collision>
  </link>
  <link name="handmount_RIGHT">
    <inertial>
      <origin xyz="-1.00583e-07 -1.87936e-09 -0.011975" rpy="0 0 0"/>
      <mass value="0.093"/>
      <inertia ixx="5.14855e-05" ixy="0" ixz="0" iyy="7.67627e-05" iyz="0" izz="5.20184e-05"/>
    </inertial>
    <visual>
      <origin xyz="-9.87737e-08 -9.31323e-10 -0.039785" rpy="0 0 0"/>
      <geometry><box size="0.058662 0.046 0.017431"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-9.87737e-08 -9.31323e-10 -0.039785" rpy="0 0 0"/>
      <geometry><box size="0.058662 0.046 0.017431"/></geometry>
    </collision>
    <visual>
      <origin xyz="-9.87202e-08 3.43855e-05 -0.026353" rpy="0 0 0"/>
      <geometry><box size="0.068085 0.024069 0.021431"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-9.87202e-08 3.43855e-05 -0.026353" rpy="0 0 0"/>
      <geometry><box size="0.068085 0.024069 0.021431"/></geometry>
    </collision>
    <visual>
      <origin xyz="-1.00583e-07 -1.87936e-09 -0.000163937" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.023414" length="0.074085"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-1.00583e-07 -1.87936e-09 -0.000163937" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.023414" length="0.074085"/></geometry>
    </collision>
  </link>
  <link name="palm">
    <inertial>
      <origin xyz="-0.003021 0.001482 -0.05375" rpy="0 0 0"/>
      <mass value="0.663"/>
      <inertia ixx="0.001109" ixy="8.60596e-05" ixz="7.94651e-05" iyy="0.000981579" iyz="-3.33176e-05" izz="0.001009"/>
    </inertial>
    <visual>
      <origin xyz="-0.00137 -0.00018443 -0.099171" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.015926" length="0.096421"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.00137 -0.00018443 -0.099171" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.015926" length="0.096421"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.015389 -0.000166646 -0.098809" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.010888" length="0.096484"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.015389 -0.000166646 -0.098809" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.010888" length="0.096484"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.00125 -0.000184428 -0.062447" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.03929" length="0.103"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.00125 -0.000184428 -0.062447" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.03929" length="0.103"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.01175 -0.037434 -0.031293" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.018549" length="0.04"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.01175 -0.037434 -0.031293" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.018549" length="0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.01825 -0.037256 -0.031293" rpy="0 0 0"/>
      <geometry><cylinder radius="0.020076" length="0.027467"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.01825 -0.037256 -0.031293" rpy="0 0 0"/>
      <geometry><cylinder radius="0.020076" length="0.027467"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.00125 0.011066 -0.03052" rpy="0 0 0"/>
      <geometry><box size="0.066 0.0805 0.029013"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.00125 0.011066 -0.03052" rpy="0 0 0"/>
      <geometry><box size="0.066 0.0805 0.029013"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.00221 -0.000994999 -0.009507" rpy="0 0 0"/>
      <geometry><box size="0.04158 0.05201 0.025013"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.00221 -0.000994999 -0.009507" rpy="0 0 0"/>
      <geometry><box size="0.04158 0.05201 0.025013"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.006255 0.031015 -0.014037" rpy="0 0 0"/>
      <geometry><box size="0.04967 0.02401 0.015953"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.006255 0.031015 -0.014037" rpy="0 0 0"/>
      <geometry><box size="0.04967 0.02401 0.015953"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.01779 -0.005744 -0.009507" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.01276" length="0.042513"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.01779 -0.005744 -0.009507" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.01276" length="0.042513"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.020103 0.028885 -0.014037" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015019" length="0.015953"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.020103 0.028885 -0.014037" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015019" length="0.015953"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.098729 0.028 -0.028956" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.010497" length="0.022066"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.098729 0.028 -0.028956" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.010497" length="0.022066"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.08959 0.02797 -0.029253" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.013175" length="0.017076"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.08959 0.02797 -0.029253" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.013175" length="0.017076"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.078283 0.028 -0.029173" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.013248" length="0.017538"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.078283 0.028 -0.029173" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.013248" length="0.017538"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.052745 0.028 -0.03" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.016104" length="0.045538"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.052745 0.028 -0.03" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.016104" length="0.045538"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.025562 0.028 -0.031" rpy="0 0 0"/>
      <geometry><cylinder radius="0.014661" length="0.03105"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="-0.025562 0.028 -0.031" rpy="0 0 0"/>
      <geometry><cylinder radius="0.014661" length="0.03105"/></geometry>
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
  <!-- Simple hand: two fingers below the palm sliding along ±y, 0–100 mm opening. Closed
       (opening 0) they are the real H2 hand's index, ring and pinky fingers held straight:
       the left finger envelopes the index and half the ring finger, the right one the pinky and
       the other half; the palm also envelopes the thumb, straight as at zero. -->
  <link name="hand_finger_left">
    <inertial>
      <origin xyz="-0.000139711 0.017996 -0.027806" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="5.72054e-05" ixy="-1.88109e-08" ixz="1.69342e-07" iyy="5.26084e-05" iyz="3.21439e-07" izz="1.04058e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.000448674 0.018709 -0.075791" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.011437" length="0.043417"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0.000448674 0.018709 -0.075791" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.011437" length="0.043417"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.000147042 0.018709 -0.061561" rpy="0 0 0"/>
      <geometry><box size="0.020946 0.043417 0.025571"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0.000147042 0.018709 -0.061561" rpy="0 0 0"/>
      <geometry><box size="0.020946 0.043417 0.025571"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.000533399 0.018016 -0.02199" rpy="0 0 0"/>
      <geometry><box size="0.027285 0.042033 0.065571"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="-0.000533399 0.018016 -0.02199" rpy="0 0 0"/>
      <geometry><box size="0.027285 0.042033 0.065571"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.000576332 0.003194 0.015543" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.015114" length="0.012388"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0.000576332 0.003194 0.015543" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.015114" length="0.012388"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.000576332 0.028 0.015543" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.015114" length="0.018776"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0.000576332 0.028 0.015543" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.015114" length="0.018776"/></geometry>
    </collision>
  </link>
  <gazebo reference="hand_finger_left">
    <mu1>1</mu1>
    <mu2>1</mu2>
  </gazebo>
  <link name="hand_finger_right">
    <inertial>
      <origin xyz="-0.000138196 -0.017851 -0.02716" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="5.78822e-05" ixy="2.7264e-08" ixz="7.51232e-08" iyy="5.31967e-05" iyz="-7.28253e-07" izz="1.03977e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.000448674 -0.018709 -0.075791" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.011437" length="0.043417"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0.000448674 -0.018709 -0.075791" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.011437" length="0.043417"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.000147042 -0.018709 -0.061561" rpy="0 0 0"/>
      <geometry><box size="0.020946 0.043417 0.025571"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0.000147042 -0.018709 -0.061561" rpy="0 0 0"/>
      <geometry><box size="0.020946 0.043417 0.025571"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.000533399 -0.018016 -0.02199" rpy="0 0 0"/>
      <geometry><box size="0.027285 0.042033 0.065571"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="-0.000533399 -0.018016 -0.02199" rpy="0 0 0"/>
      <geometry><box size="0.027285 0.042033 0.065571"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.000576332 -0.028 0.015543" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.015114" length="0.018776"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0.000576332 -0.028 0.015543" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.015114" length="0.018776"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.003837 -0.003194 0.016796" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.012867" length="0.012388"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="-0.003837 -0.003194 0.016796" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.012867" length="0.012388"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.005911 -0.003694 0.016073" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009014" length="0.022554"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0.005911 -0.003694 0.016073" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009014" length="0.022554"/></geometry>
    </collision>
  </link>
  <gazebo reference="hand_finger_right">
    <mu1>1</mu1>
    <mu2>1</mu2>
  </gazebo>
  <!-- between the fingers, 3 cm above their tips (17.2 cm below the palm frame) -->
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
  <!-- Calibration marker for the ToF-to-robot calibration: a matte white sphere (30 mm
       radius) on the back of the palm (its +x side), where the trunk camera sees it when the
       hand is held out over the belt. The calib_marker frame is the sphere's centre. -->
  <link name="calib_marker">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="7.2e-06" ixy="0" ixz="0" iyy="7.2e-06" iyz="0" izz="7.2e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <joint name="palm-calib_marker" type="fixed">
    <origin xyz="0.095 0 -0.06" rpy="0 0 0"/>
    <parent link="palm"/>
    <child link="calib_marker"/>
  </joint>
  <!-- S2R1 head -->
  <link name="neck_tilt">
    <inertial>
      <origin xyz="-0.002 0 0.035" rpy="0 0 0"/>
      <mass value="0.94"/>
      <inertia ixx="0.002077" ixy="0" ixz="0" iyy="0.002101" iyz="0" izz="0.000929033"/>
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
      <inertia ixx="6.135e-05" ixy="0" ixz="0" iyy="6.135e-05" iyz="0" izz="6.135e-05"/>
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
      <inertia ixx="7.44e-05" ixy="0" ixz="0" iyy="7.44e-05" iyz="0" izz="7.44e-05"/>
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
      <inertia ixx="3.33333e-06" ixy="0" ixz="0" iyy="3.33333e-06" iyz="0" izz="3.33333e-06"/>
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
      <inertia ixx="2.75542e-05" ixy="0" ixz="0" iyy="1.95542e-05" iyz="0" izz="2.00333e-05"/>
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
      <inertia ixx="2.75542e-05" ixy="0" ixz="0" iyy="1.95542e-05" iyz="0" izz="2.00333e-05"/>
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
      <inertia ixx="0.000330958" ixy="0" ixz="0" iyy="0.000346586" iyz="0" izz="0.000346586"/>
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
