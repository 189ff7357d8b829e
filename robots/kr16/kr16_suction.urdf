<?xml version="1.0"?>
<!-- KUKA KR 16-2 with a vacuum suction tool, written for celltwin from the facts in
     shared/reference/robots_and_sensors.md §1 (not derived from any vendor mesh or file).
     Kinematic chain, joint names, axes, position and velocity limits and the flange/tool0
     frames are exactly those of ros-industrial kuka_kr16_support (kr16_2_macro.xacro).
     Geometry: boxes enveloping each link's real collision mesh (bounding boxes of §1.1, plus
     5 mm). Masses: our estimates summing to about 233 kg (KUKA quotes about 235 kg);
     inertias are those of the envelope boxes. Efforts and accelerations are plausible
     values for a 16 kg-payload arm, not datasheet figures (none was available). -->
<robot name="kr16">
  <material name="orange"><color rgba="1 0.4 0 1"/></material>
  <material name="black"><color rgba="0.12 0.12 0.12 1"/></material>
  <material name="grey"><color rgba="0.55 0.55 0.58 1"/></material>
  <material name="pad"><color rgba="0.2 0.2 0.25 1"/></material>
  <material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="-0.06 0 0.1985" rpy="0 0 0"/>
      <mass value="72"/>
      <inertia ixx="2.78259" ixy="0" ixz="0" iyy="3.88371" iyz="0" izz="4.678512"/>
    </inertial>
    <visual>
      <origin xyz="-0.06 0 0.1985" rpy="0 0 0"/>
      <geometry><box size="0.694 0.546 0.407"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="-0.06 0 0.1985" rpy="0 0 0"/>
      <geometry><box size="0.694 0.546 0.407"/></geometry>
    </collision>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="0.0615 0 -0.06" rpy="0 0 0"/>
      <mass value="60"/>
      <inertia ixx="2.62642" ixy="0" ixz="0" iyy="3.378565" iyz="0" izz="3.777145"/>
    </inertial>
    <visual>
      <origin xyz="0.0615 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.673 0.55 0.472"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.0615 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.673 0.55 0.472"/></geometry>
    </collision>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0.341 -0.177 0" rpy="0 0 0"/>
      <mass value="42"/>
      <inertia ixx="0.3395" ixy="0" ixz="0" iyy="2.858716" iyz="0" izz="2.827916"/>
    </inertial>
    <visual>
      <origin xyz="0.341 -0.177 0" rpy="0 0 0"/>
      <geometry><box size="0.874 0.21 0.23"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.341 -0.177 0" rpy="0 0 0"/>
      <geometry><box size="0.874 0.21 0.23"/></geometry>
    </collision>
  </link>
  <link name="link_3">
    <inertial>
      <origin xyz="0.0235 0.048 -0.029" rpy="0 0 0"/>
      <mass value="38"/>
      <inertia ixx="0.647279" ixy="0" ixz="0" iyy="2.153856" iyz="0" izz="2.23871"/>
    </inertial>
    <visual>
      <origin xyz="0.0235 0.048 -0.029" rpy="0 0 0"/>
      <geometry><box size="0.769 0.34 0.298"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.0235 0.048 -0.029" rpy="0 0 0"/>
      <geometry><box size="0.769 0.34 0.298"/></geometry>
    </collision>
  </link>
  <link name="link_4">
    <inertial>
      <origin xyz="-0.1025 0 0" rpy="0 0 0"/>
      <mass value="12"/>
      <inertia ixx="0.053792" ixy="0" ixz="0" iyy="0.143177" iyz="0" izz="0.143177"/>
    </inertial>
    <visual>
      <origin xyz="-0.1025 0 0" rpy="0 0 0"/>
      <geometry><box size="0.341 0.164 0.164"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="-0.1025 0 0" rpy="0 0 0"/>
      <geometry><box size="0.341 0.164 0.164"/></geometry>
    </collision>
  </link>
  <link name="link_5">
    <inertial>
      <origin xyz="0.0445 0.006 0" rpy="0 0 0"/>
      <mass value="6.5"/>
      <inertia ixx="0.033042" ixy="0" ixz="0" iyy="0.034661" iyz="0" izz="0.049394"/>
    </inertial>
    <visual>
      <origin xyz="0.0445 0.006 0" rpy="0 0 0"/>
      <geometry><box size="0.217 0.21 0.13"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.0445 0.006 0" rpy="0 0 0"/>
      <geometry><box size="0.217 0.21 0.13"/></geometry>
    </collision>
  </link>
  <link name="link_6">
    <inertial>
      <origin xyz="0.152 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.0007744" ixy="0" ixz="0" iyy="0.000419467" iyz="0" izz="0.000419467"/>
    </inertial>
    <visual>
      <origin xyz="0.152 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.044" length="0.022"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.152 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.044" length="0.022"/></geometry>
    </collision>
  </link>
  <!-- KUKA $ROBROOT frame (identity) -->
  <link name="base"/>
  <!-- REP-199 attachment frame: x out of the flange -->
  <link name="flange"/>
  <!-- KUKA $TOOL frame: z out of the flange -->
  <link name="tool0"/>
  <joint name="base_link-base" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="base"/>
  </joint>
  <joint name="joint_a1" type="revolute">
    <origin xyz="0 0 0.675" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link_1"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.22885911619" upper="3.22885911619" velocity="2.722713633111154" effort="3400" acceleration="8"/>
    <dynamics damping="20" friction="0"/>
  </joint>
  <joint name="joint_a2" type="revolute">
    <origin xyz="0.26 0 0" rpy="0 0 0"/>
    <parent link="link_1"/>
    <child link="link_2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.70526034059" upper="0.610865238198" velocity="2.722713633111154" effort="3400" acceleration="8"/>
    <dynamics damping="20" friction="0"/>
  </joint>
  <joint name="joint_a3" type="revolute">
    <origin xyz="0.68 0 0" rpy="0 0 0"/>
    <parent link="link_2"/>
    <child link="link_3"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.26892802759" upper="2.68780704807" velocity="2.722713633111154" effort="1800" acceleration="8"/>
    <dynamics damping="10" friction="0"/>
  </joint>
  <joint name="joint_a4" type="revolute">
    <origin xyz="0.67 0 -0.035" rpy="0 0 0"/>
    <parent link="link_3"/>
    <child link="link_4"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.10865238198" upper="6.10865238198" velocity="5.759586531581287" effort="420" acceleration="16"/>
    <dynamics damping="2" friction="0"/>
  </joint>
  <joint name="joint_a5" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="link_4"/>
    <child link="link_5"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.26892802759" upper="2.26892802759" velocity="5.759586531581287" effort="420" acceleration="16"/>
    <dynamics damping="2" friction="0"/>
  </joint>
  <joint name="joint_a6" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="link_5"/>
    <child link="link_6"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.10865238198" upper="6.10865238198" velocity="10.733774899765127" effort="220" acceleration="30"/>
    <dynamics damping="1" friction="0"/>
  </joint>
  <joint name="joint_a6-flange" type="fixed">
    <origin xyz="0.158 0 0" rpy="0 0 0"/>
    <parent link="link_6"/>
    <child link="flange"/>
  </joint>
  <joint name="flange-tool0" type="fixed">
    <origin xyz="0 0 0" rpy="0 1.570796 0"/>
    <parent link="flange"/>
    <child link="tool0"/>
  </joint>
  <!-- Vacuum suction tool on tool0: a flange adapter (80 mm diameter, 50 mm long, carrying
       the vacuum connection), a slim lance (16 mm tube, 270 mm) that reaches between heaped
       parts and keeps the wrist above the bin walls, and a 16 mm bellows cup (20 mm long).
       The collision shapes are these cylinders. `suction_cup` is the centre of the sealing
       lip with z along the cup axis out of the face (340 mm from the flange); `tcp` is the
       same frame. The vacuum (cup radius, pressure, seal tolerances) is set in the world
       file ([robots.suction], worlds/README.md). Rubber lip: friction 1.0. -->
  <link name="suction_tool">
    <inertial>
      <origin xyz="0 0 0.070714" rpy="0 0 0"/>
      <mass value="0.63"/>
      <inertia ixx="0.004662" ixy="0" ixz="0" iyy="0.004662" iyz="0" izz="0.00036576"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.05"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.05"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.185" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.27"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.185" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.27"/></geometry>
    </collision>
  </link>
  <link name="suction_cup">
    <inertial>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="9.86667e-07" ixy="0" ixz="0" iyy="9.86667e-07" iyz="0" izz="6.4e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.02"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.02"/></geometry>
    </collision>
  </link>
  <gazebo reference="suction_cup">
    <mu1>1</mu1>
    <mu2>1</mu2>
  </gazebo>
  <!-- tool centre point: the centre of the cup lip -->
  <link name="tcp"/>
  <!-- No calibration marker on this tool: over the bin the wrist hides anything on the
       lance from the DFD sensor above, and a bracket near the cup strikes the bin walls. The
       cell calibrates hand-eye by placing a calibration cube with the cup instead. -->
  <joint name="tool0-suction_tool" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="tool0"/>
    <child link="suction_tool"/>
  </joint>
  <joint name="suction_tool-suction_cup" type="fixed">
    <origin xyz="0 0 0.34" rpy="0 0 0"/>
    <parent link="suction_tool"/>
    <child link="suction_cup"/>
  </joint>
  <joint name="suction_cup-tcp" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="suction_cup"/>
    <child link="tcp"/>
  </joint>
</robot>
