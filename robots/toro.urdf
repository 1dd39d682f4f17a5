<?xml version="1.0"?>
<!--
  DLR TORO humanoid, hand-written for walkmimic (robots/toro.urdf).

  Source of the numbers: the fact sheet shared/robots/TORO-FACTS.md. No official
  TORO model is public; the sheet transcribes a kinematic/inertial parameter set
  of TORO that circulates in academic robotics code, cross-checked against the
  figures in section V of the paper [P] (shared/seed/000_37856fc3fccf6480.txt).
  Every joint origin, rpy, axis, limit (lower, upper, velocity, effort) and
  every link mass, COM offset and inertia (about the COM, in link axes) below
  is copied from that sheet unchanged.

  Estimates (not in the source parameter set):
  * knee lower limit 0 (the source gives -1.8326..1.8326; a knee bending
    backwards is not physical, so the range is [0, 1.8326] as the sheet advises).
  * r_sole / l_sole frames: derived from the sheet's sole geometry (190 mm x
    95 mm plate, ankle axis 55 mm in front of the heel edge, centred laterally):
    the sole centre is 0.095 - 0.055 = 0.040 m in front of the ankle axis, and
    the sole plane is 0.1189 m below it, so origin (0.040, 0, -0.1189). The sole
    links are massless.
  * all visual/collision geometry (boxes, cylinders, a sphere) is a rough guess
    of plausible size for display; it plays no role in the dynamics.

  Checks (pinocchio 4.1, free-flyer root, all joints at 0): total mass
  74.68906 kg (the sum of the sheet's table); pelvis origin 1.16428 m above
  the sole plane; whole-body COM at (-0.01027, -0.00174, -0.14291) m in the
  pelvis frame, i.e. 1.02137 m above the soles (the sheet says "about 0.147
  below the pelvis"; the table's own numbers give 0.1429). The arm chains were
  checked at zero angles: both arms hang straight down beside the trunk, the
  joint axes and link COMs/inertias of the left arm are the mirror images of
  the right arm's (within 1 mm / 1 %), so the sheet's rotated arm frames are
  self-consistent. Two COM entries of the sheet look odd but are kept as
  given: r_/l_thigh COM 0.048 m ABOVE the hip-pitch axis (while hip2's COM
  is 0.118 m below it), and r_/l_foot COM 0.045 m ABOVE the ankle axis.

  Joint order in a pinocchio model built from this file is depth-first in
  file order; walkmimic takes its joint order from robots/toro.toml, not
  from here.
-->
<robot name="toro">

  <!-- Pelvis (floating base) -->
  <link name="pelvis">
    <inertial>
      <origin xyz="-0.02538 -0.00035 -0.10772" rpy="0 0 0"/>
      <mass value="5.61746"/>
      <inertia ixx="0.05667416" iyy="0.01410099" izz="0.05191846" ixy="-0.0000604001" ixz="-0.001093337" iyz="-0.0000343105"/>
    </inertial>
    <visual>
      <origin xyz="-0.02 0 -0.07" rpy="0 0 0"/>
      <geometry><box size="0.16 0.26 0.14"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.02 0 -0.07" rpy="0 0 0"/>
      <geometry><box size="0.16 0.26 0.14"/></geometry>
    </collision>
  </link>

  <!-- Right leg: hip roll (x) -> hip pitch (y) -> hip yaw (z) -> knee (y) -> ankle roll (x) -> ankle pitch (y) -->
  <joint name="r_hip_roll" type="revolute">
    <parent link="pelvis"/>
    <child link="r_hip1"/>
    <origin xyz="0 -0.100 -0.1254789680" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5708" upper="0.7854" velocity="1.9199" effort="176"/>
  </joint>
  <link name="r_hip1">
    <inertial>
      <origin xyz="0.01402 -0.00039 -0.08077" rpy="0 0 0"/>
      <mass value="2.77522"/>
      <inertia ixx="0.01322412" iyy="0.01282264" izz="0.00556608" ixy="-0.0002500743" ixz="-0.002233346" iyz="-0.0004034797"/>
    </inertial>
  </link>
  <joint name="r_hip_pitch" type="revolute">
    <parent link="r_hip1"/>
    <child link="r_hip2"/>
    <origin xyz="0 -0.035 -0.120" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0071" upper="1.5708" velocity="2.7402" effort="100"/>
  </joint>
  <link name="r_hip2">
    <inertial>
      <origin xyz="-0.00044 -0.01348 -0.11811" rpy="0 0 0"/>
      <mass value="2.24505"/>
      <inertia ixx="0.01867677" iyy="0.01828768" izz="0.004139116" ixy="0.0000149158" ixz="-0.0000216283" iyz="0.002908895"/>
    </inertial>
  </link>
  <joint name="r_hip_yaw" type="revolute">
    <parent link="r_hip2"/>
    <child link="r_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" velocity="2.7402" effort="100"/>
  </joint>
  <link name="r_thigh">
    <inertial>
      <origin xyz="-0.00018 0.01978 0.04757" rpy="0 0 0"/>
      <mass value="2.62745"/>
      <inertia ixx="0.01818534" iyy="0.01779575" izz="0.004645829" ixy="0.0000220452" ixz="-0.0000193978" iyz="0.001847459"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.4"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.4"/></geometry>
    </collision>
  </link>
  <joint name="r_knee" type="revolute">
    <parent link="r_thigh"/>
    <child link="r_shank"/>
    <origin xyz="0 0 -0.3999000880" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="1.8326" velocity="3.0718" effort="165"/>
  </joint>
  <link name="r_shank">
    <inertial>
      <origin xyz="-0.00137 -0.00749 -0.16979" rpy="0 0 0"/>
      <mass value="5.70354"/>
      <inertia ixx="0.09048211" iyy="0.08919277" izz="0.01391873" ixy="0.0002627257" ixz="0.0006447136" iyz="0.009835946"/>
    </inertial>
    <visual>
      <origin xyz="0 0.011 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.4"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0.011 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.4"/></geometry>
    </collision>
  </link>
  <joint name="r_ankle_roll" type="revolute">
    <parent link="r_shank"/>
    <child link="r_ankle"/>
    <origin xyz="0 0.02205 -0.400" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.3403" upper="0.3403" velocity="2.0944" effort="50"/>
  </joint>
  <link name="r_ankle">
    <inertial>
      <origin xyz="0.01428 0.00010 -0.00006" rpy="0 0 0"/>
      <mass value="0.39067"/>
      <inertia ixx="0.0005022947" iyy="0.0004818338" izz="0.0007966313" ixy="-0.0000013421" ixz="0.0000010653" iyz="0.0000001977"/>
    </inertial>
  </link>
  <joint name="r_ankle_pitch" type="revolute">
    <parent link="r_ankle"/>
    <child link="r_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.7804" upper="0.7804" velocity="3.0718" effort="165"/>
  </joint>
  <link name="r_foot">
    <inertial>
      <origin xyz="-0.0012549156 -0.0000424296 0.0453354" rpy="0 0 0"/>
      <mass value="1.4241951"/>
      <inertia ixx="0.0039254437" iyy="0.0056384521" izz="0.0049198016" ixy="-0.0000052044" ixz="0.0014223826" iyz="0.0000040064"/>
    </inertial>
    <visual>
      <origin xyz="0.040 0 -0.1039" rpy="0 0 0"/>
      <geometry><box size="0.19 0.095 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.040 0 -0.1039" rpy="0 0 0"/>
      <geometry><box size="0.19 0.095 0.03"/></geometry>
    </collision>
  </link>
  <!-- Sole frame at the centre of the 190 x 95 mm sole plate (placement derived, see header) -->
  <joint name="r_sole_joint" type="fixed">
    <parent link="r_foot"/>
    <child link="r_sole"/>
    <origin xyz="0.040 0 -0.1189" rpy="0 0 0"/>
  </joint>
  <link name="r_sole"/>

  <!-- Left leg: mirror of the right leg in y (own inertias and hip-roll / ankle-pitch limits) -->
  <joint name="l_hip_roll" type="revolute">
    <parent link="pelvis"/>
    <child link="l_hip1"/>
    <origin xyz="0 0.100 -0.1254789680" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.7804" upper="1.5708" velocity="1.9199" effort="176"/>
  </joint>
  <link name="l_hip1">
    <inertial>
      <origin xyz="0.01402 0.00040 -0.08039" rpy="0 0 0"/>
      <mass value="2.77522"/>
      <inertia ixx="0.01314185" iyy="0.0127404" izz="0.005566058" ixy="0.0002490634" ixz="-0.002216861" iyz="0.00038746"/>
    </inertial>
  </link>
  <joint name="l_hip_pitch" type="revolute">
    <parent link="l_hip1"/>
    <child link="l_hip2"/>
    <origin xyz="0 0.035 -0.120" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0071" upper="1.5708" velocity="2.7402" effort="100"/>
  </joint>
  <link name="l_hip2">
    <inertial>
      <origin xyz="0.00044 0.01348 -0.11811" rpy="0 0 0"/>
      <mass value="2.24505"/>
      <inertia ixx="0.01867677" iyy="0.01828768" izz="0.004139116" ixy="0.0000149158" ixz="0.0000216283" iyz="-0.002908895"/>
    </inertial>
  </link>
  <joint name="l_hip_yaw" type="revolute">
    <parent link="l_hip2"/>
    <child link="l_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" velocity="2.7402" effort="100"/>
  </joint>
  <link name="l_thigh">
    <inertial>
      <origin xyz="0.00018 -0.01978 0.04757" rpy="0 0 0"/>
      <mass value="2.62745"/>
      <inertia ixx="0.01818534" iyy="0.01779575" izz="0.004645829" ixy="0.0000220452" ixz="0.0000193978" iyz="-0.001847459"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.4"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.4"/></geometry>
    </collision>
  </link>
  <joint name="l_knee" type="revolute">
    <parent link="l_thigh"/>
    <child link="l_shank"/>
    <origin xyz="0 0 -0.3999000880" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="1.8326" velocity="3.0718" effort="165"/>
  </joint>
  <link name="l_shank">
    <inertial>
      <origin xyz="-0.00172 0.00752 -0.16973" rpy="0 0 0"/>
      <mass value="5.70354"/>
      <inertia ixx="0.09044663" iyy="0.08915879" izz="0.01390489" ixy="-0.0001614719" ixz="0.0007332664" iyz="-0.009818525"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.011 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.4"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 -0.011 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.4"/></geometry>
    </collision>
  </link>
  <joint name="l_ankle_roll" type="revolute">
    <parent link="l_shank"/>
    <child link="l_ankle"/>
    <origin xyz="0 -0.02205 -0.400" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.3403" upper="0.3403" velocity="2.0944" effort="50"/>
  </joint>
  <link name="l_ankle">
    <inertial>
      <origin xyz="0.01428 0.00010 -0.00006" rpy="0 0 0"/>
      <mass value="0.39067"/>
      <inertia ixx="0.0005022947" iyy="0.0004818338" izz="0.0007966313" ixy="-0.0000013421" ixz="0.0000010653" iyz="0.0000001977"/>
    </inertial>
  </link>
  <joint name="l_ankle_pitch" type="revolute">
    <parent link="l_ankle"/>
    <child link="l_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.7854" upper="0.7854" velocity="3.0718" effort="165"/>
  </joint>
  <link name="l_foot">
    <inertial>
      <origin xyz="-0.0012549156 0.0000424296 0.0453354" rpy="0 0 0"/>
      <mass value="1.4241951"/>
      <inertia ixx="0.0039235265" iyy="0.0056313673" izz="0.0049161089" ixy="0.0000049045" ixz="0.0014182543" iyz="-0.0000046132"/>
    </inertial>
    <visual>
      <origin xyz="0.040 0 -0.1039" rpy="0 0 0"/>
      <geometry><box size="0.19 0.095 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.040 0 -0.1039" rpy="0 0 0"/>
      <geometry><box size="0.19 0.095 0.03"/></geometry>
    </collision>
  </link>
  <!-- Sole frame at the centre of the 190 x 95 mm sole plate (placement derived, see header) -->
  <joint name="l_sole_joint" type="fixed">
    <parent link="l_foot"/>
    <child link="l_sole"/>
    <origin xyz="0.040 0 -0.1189" rpy="0 0 0"/>
  </joint>
  <link name="l_sole"/>

  <!-- Torso -->
  <joint name="torso_yaw" type="revolute">
    <parent link="pelvis"/>
    <child link="trunk"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" velocity="2.7402" effort="100"/>
  </joint>
  <link name="trunk">
    <inertial>
      <origin xyz="-0.07723 -0.00643 0.19452" rpy="0 0 0"/>
      <mass value="18.97943"/>
      <inertia ixx="0.3855858" iyy="0.3964879" izz="0.1987808" ixy="-0.008114826" ixz="0.03658901" iyz="0.01534332"/>
    </inertial>
    <visual>
      <origin xyz="-0.06 0 0.20" rpy="0 0 0"/>
      <geometry><box size="0.22 0.36 0.36"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.06 0 0.20" rpy="0 0 0"/>
      <geometry><box size="0.22 0.36 0.36"/></geometry>
    </collision>
  </link>

  <!-- Right arm -->
  <joint name="r_arm_1" type="revolute">
    <parent link="trunk"/>
    <child link="r_arm1"/>
    <origin xyz="0 -0.2590563550 0.3552250220" rpy="1.0471975512 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" velocity="2.7402" effort="100"/>
  </joint>
  <link name="r_arm1">
    <inertial>
      <origin xyz="-0.01831 -0.0004571088 -0.0550082644" rpy="0 0 0"/>
      <mass value="2.23961"/>
      <inertia ixx="0.01634478" iyy="0.0168339022" izz="0.0042262898" ixy="-0.0000450521" ixz="0.0016914376" iyz="0.0000513506"/>
    </inertial>
  </link>
  <joint name="r_arm_2" type="revolute">
    <parent link="r_arm1"/>
    <child link="r_arm2"/>
    <origin xyz="0.05395 0 0" rpy="0 0 1.5707963268"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.2618" upper="3.1416" velocity="2.7402" effort="100"/>
  </joint>
  <link name="r_arm2">
    <inertial>
      <origin xyz="-0.0171459632 0.01577 -0.0099223205" rpy="0 0 0"/>
      <mass value="1.09938"/>
      <inertia ixx="0.001948569" iyy="0.003212363" izz="0.002429879" ixy="-0.0002409816" ixz="-0.0004213554" iyz="-0.0001401085"/>
    </inertial>
  </link>
  <joint name="r_arm_3" type="revolute">
    <parent link="r_arm2"/>
    <child link="r_arm3"/>
    <origin xyz="0 0 0" rpy="-3.1415926536 -1.0471975512 -3.1415926536"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.8326" upper="1.8326" velocity="2.0944" effort="40"/>
  </joint>
  <link name="r_arm3">
    <inertial>
      <origin xyz="-0.00241 -0.01018 0.201" rpy="0 0 0"/>
      <mass value="2.36291"/>
      <inertia ixx="0.0188188" iyy="0.01852735" izz="0.003504202" ixy="-0.0001558288" ixz="0.0007985828" iyz="0.002010361"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.015 0.156" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.31"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 -0.015 0.156" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.31"/></geometry>
    </collision>
  </link>
  <joint name="r_arm_4" type="revolute">
    <parent link="r_arm3"/>
    <child link="r_arm4"/>
    <origin xyz="0 -0.030 0.3129" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="2.5831" velocity="2.0944" effort="40"/>
  </joint>
  <link name="r_arm4">
    <inertial>
      <origin xyz="-0.01849 0.0167 0.02927" rpy="0 0 0"/>
      <mass value="0.7187"/>
      <inertia ixx="0.001366428" iyy="0.001383057" izz="0.001047353" ixy="-0.0001050223" ixz="-0.0001630621" iyz="-0.000300393"/>
    </inertial>
    <visual>
      <origin xyz="-0.006 0.015 0.153" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.3"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.006 0.015 0.153" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="r_arm_5" type="revolute">
    <parent link="r_arm4"/>
    <child link="r_arm5"/>
    <origin xyz="-0.0115 0.030 0.3059" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5307" upper="2.0595" velocity="2.0944" effort="40"/>
  </joint>
  <link name="r_arm5">
    <inertial>
      <origin xyz="0.00052 0.0004 -0.11684" rpy="0 0 0"/>
      <mass value="2.27862"/>
      <inertia ixx="0.01797116" iyy="0.01830941" izz="0.002992619" ixy="-0.0000199261" ixz="0.0000759583" iyz="0.0006364064"/>
    </inertial>
  </link>
  <joint name="r_arm_6" type="revolute">
    <parent link="r_arm5"/>
    <child link="r_arm6"/>
    <origin xyz="0 -0.014 0.056" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8326" upper="1.8326" velocity="2.0944" effort="35"/>
  </joint>
  <link name="r_arm6">
    <inertial>
      <origin xyz="0.0000334374 -0.00224402 -0.0512098" rpy="0 0 0"/>
      <mass value="0.28637472"/>
      <inertia ixx="0.0021686577" iyy="0.0032369857" izz="0.0015915745" ixy="-0.0000000609" ixz="-0.00000017" iyz="-0.0000011072"/>
    </inertial>
  </link>

  <!-- Left arm -->
  <joint name="l_arm_1" type="revolute">
    <parent link="trunk"/>
    <child link="l_arm1"/>
    <origin xyz="0 0.2590563550 0.3552250220" rpy="2.0943951024 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" velocity="2.7402" effort="100"/>
  </joint>
  <link name="l_arm1">
    <inertial>
      <origin xyz="-0.01831 0.0004570513 0.0550116361" rpy="0 0 0"/>
      <mass value="2.23961"/>
      <inertia ixx="0.01634394" iyy="0.0168330402" izz="0.0042263208" ixy="0.0000450567" ixz="-0.0016915732" iyz="0.0000513268"/>
    </inertial>
  </link>
  <joint name="l_arm_2" type="revolute">
    <parent link="l_arm1"/>
    <child link="l_arm2"/>
    <origin xyz="0.05395 0 0" rpy="-0.5235987756 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.2618" upper="3.1416" velocity="2.7402" effort="100"/>
  </joint>
  <link name="l_arm2">
    <inertial>
      <origin xyz="-0.01577 -0.01981 -0.00002" rpy="0 0 0"/>
      <mass value="1.09938"/>
      <inertia ixx="0.003212363" iyy="0.001703992" izz="0.002674456" ixy="0.0002787504" ixz="0.0000008467" iyz="-0.0000022644"/>
    </inertial>
  </link>
  <joint name="l_arm_3" type="revolute">
    <parent link="l_arm2"/>
    <child link="l_arm3"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8326" upper="1.8326" velocity="2.0944" effort="40"/>
  </joint>
  <link name="l_arm3">
    <inertial>
      <origin xyz="0.01018 -0.20202 0.00219" rpy="0 0 0"/>
      <mass value="2.36291"/>
      <inertia ixx="0.01853119" iyy="0.003505793" izz="0.01881585" ixy="0.002005925" ixz="-0.0001209208" iyz="0.0007827924"/>
    </inertial>
    <visual>
      <origin xyz="0.015 -0.156 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.045" length="0.31"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.015 -0.156 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.045" length="0.31"/></geometry>
    </collision>
  </link>
  <joint name="l_arm_4" type="revolute">
    <parent link="l_arm3"/>
    <child link="l_arm4"/>
    <origin xyz="0.030 -0.3128 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="2.5831" velocity="2.0944" effort="40"/>
  </joint>
  <link name="l_arm4">
    <inertial>
      <origin xyz="-0.01687 -0.02916 0.01849" rpy="0 0 0"/>
      <mass value="0.7187"/>
      <inertia ixx="0.001388076" iyy="0.001047851" izz="0.001372046" ixy="-0.0003019505" ixz="-0.0001053814" iyz="-0.0001648003"/>
    </inertial>
    <visual>
      <origin xyz="-0.015 -0.153 0.006" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.04" length="0.3"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.015 -0.153 0.006" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.04" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="l_arm_5" type="revolute">
    <parent link="l_arm4"/>
    <child link="l_arm5"/>
    <origin xyz="-0.030 -0.3058 0.0115" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5307" upper="2.0595" velocity="2.0944" effort="40"/>
  </joint>
  <link name="l_arm5">
    <inertial>
      <origin xyz="-0.0004 0.11684 0.00052" rpy="0 0 0"/>
      <mass value="2.27862"/>
      <inertia ixx="0.01830941" iyy="0.002992619" izz="0.01797116" ixy="0.0006364064" ixz="0.0000199261" iyz="-0.0000759583"/>
    </inertial>
  </link>
  <joint name="l_arm_6" type="revolute">
    <parent link="l_arm5"/>
    <child link="l_arm6"/>
    <origin xyz="0.014 -0.056 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.8326" upper="1.8326" velocity="2.0944" effort="40"/>
  </joint>
  <link name="l_arm6">
    <inertial>
      <origin xyz="0.00224402 0.0512098 -0.0000334374" rpy="0 0 0"/>
      <mass value="0.28637472"/>
      <inertia ixx="0.0032369857" iyy="0.0015915745" izz="0.0021686577" ixy="-0.0000011072" ixz="0.0000000609" iyz="0.00000017"/>
    </inertial>
  </link>

  <!-- Neck -->
  <joint name="neck_yaw" type="revolute">
    <parent link="trunk"/>
    <child link="neck1"/>
    <origin xyz="0.0548813 0 0.350559" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" velocity="4.7124" effort="8.4"/>
  </joint>
  <link name="neck1">
    <inertial>
      <origin xyz="-0.01293 -0.00034 0.07212" rpy="0 0 0"/>
      <mass value="0.33644"/>
      <inertia ixx="0.0002923376" iyy="0.0003986288" izz="0.0002180134" ixy="-0.0000038209" ixz="0.0001039658" iyz="0.0000013502"/>
    </inertial>
  </link>
  <joint name="neck_pitch" type="revolute">
    <parent link="neck1"/>
    <child link="head"/>
    <origin xyz="0.056 0 0.1877" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="1.5708" velocity="4.7124" effort="8.4"/>
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="-0.0602418 -0.0022724753 -0.0231339" rpy="0 0 0"/>
      <mass value="1.45229"/>
      <inertia ixx="0.0048135662" iyy="0.0059177034" izz="0.0067590509" ixy="-0.0000203783" ixz="-0.0006221121" iyz="0.0000996016"/>
    </inertial>
    <visual>
      <origin xyz="-0.04 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.10"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.04 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.10"/></geometry>
    </collision>
  </link>
</robot>
