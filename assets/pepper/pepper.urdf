<?xml version="1.0"?>
<!-- Pepper 1.8 (JulietteY20MP), hand-authored with primitive shapes for psps-bench.
     Kinematic, limit and inertial numbers: ros-naoqi/pepper_robot pepper.urdf (S1, Apache-2.0) and
     qibullet pepper.urdf (S2, Apache-2.0); sources and revisions in README.md beside this file.
     Tree re-rooted at the ground as in qibullet (S2): base_link -> base_footprint -> Tibia -> KneePitch ->
     Pelvis -> HipPitch -> Hip -> HipRoll -> torso. No mesh data; see README.md beside this file. -->
<robot name="pepper_psps">
  <material name="white"><color rgba="0.9 0.9 0.92 1"/></material>
  <material name="grey"><color rgba="0.45 0.45 0.5 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1"/></material>
  <!-- Ground origin under the base centre (z = 0 on the floor). -->
  <link name="base_link"/>
  <joint name="base_link_fixedjoint" type="fixed">
    <parent link="base_link"/>
    <child link="base_footprint"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="base_footprint"/>
  <!-- S1 base_footprint_joint (Tibia -> base_footprint, z -0.334), inverted. -->
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="Tibia"/>
    <origin xyz="0 0 0.334" rpy="0 0 0"/>
  </joint>
  <!-- Mobile base (incl. battery). Frame at the KneePitch axis, 0.334 m above the floor. -->
  <link name="Tibia">
    <inertial>
      <origin xyz="0.00220451 0 -0.185729" rpy="0 0 0"/>
      <mass value="11.6015"/>
      <inertia ixx="0.129229" ixy="-0.000401943" ixz="0.00048556" iyy="0.122839" iyz="-1.01666e-08" izz="0.108168"/>
    </inertial>
    <visual name="base_shell">
      <origin xyz="-0.035 0 -0.128" rpy="0 0 0"/>
      <geometry><cylinder radius="0.22" length="0.358"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="base_shell">
      <origin xyz="-0.035 0 -0.128" rpy="0 0 0"/>
      <geometry><cylinder radius="0.22" length="0.358"/></geometry>
    </collision>
  </link>
  <joint name="WheelFL" type="continuous">
    <parent link="Tibia"/>
    <child link="WheelFL_link"/>
    <origin xyz="0.09 0.155 -0.264" rpy="0 0 1.07517"/>
    <axis xyz="1 0 0"/>
    <limit effort="3.25" velocity="6.28319"/>
  </joint>
  <link name="WheelFL_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.58028"/>
      <inertia ixx="0.00299756" ixy="6.3068e-07" ixz="5.56903e-06" iyy="0.00303229" iyz="-9.0408e-07" izz="0.00296585"/>
    </inertial>
    <visual name="wheel">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="dark"/>
    </visual>
    <collision name="wheel">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>
  <joint name="WheelFR" type="continuous">
    <parent link="Tibia"/>
    <child link="WheelFR_link"/>
    <origin xyz="0.09 -0.155 -0.264" rpy="0 0 -1.07517"/>
    <axis xyz="1 0 0"/>
    <limit effort="3.25" velocity="6.28319"/>
  </joint>
  <link name="WheelFR_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.58028"/>
      <inertia ixx="0.00299756" ixy="6.3068e-07" ixz="5.56903e-06" iyy="0.00303229" iyz="-9.0408e-07" izz="0.00296585"/>
    </inertial>
    <visual name="wheel">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="dark"/>
    </visual>
    <collision name="wheel">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>
  <joint name="WheelB" type="continuous">
    <parent link="Tibia"/>
    <child link="WheelB_link"/>
    <origin xyz="-0.17 0 -0.264" rpy="0 0 -3.14159"/>
    <axis xyz="1 0 0"/>
    <limit effort="3.25" velocity="6.28319"/>
  </joint>
  <link name="WheelB_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.58028"/>
      <inertia ixx="0.00299756" ixy="6.3068e-07" ixz="5.56903e-06" iyy="0.00303229" iyz="-9.0408e-07" izz="0.00296585"/>
    </inertial>
    <visual name="wheel">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="dark"/>
    </visual>
    <collision name="wheel">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>
  <!-- S1 Pelvis -> Tibia (0 0 -0.268, axis +Y) re-rooted as in S2: origin 0, axis -Y. -->
  <joint name="KneePitch" type="revolute">
    <parent link="Tibia"/>
    <child link="Pelvis"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.514872" upper="0.514872" effort="27.702" velocity="2.93276"/>
  </joint>
  <!-- Knee/thigh section. Frame at the KneePitch axis (S1 frame is 0.268 m higher, at HipPitch). -->
  <link name="Pelvis">
    <inertial>
      <origin xyz="0.00237 0 0.17146" rpy="0 0 0"/>
      <mass value="2.45917"/>
      <inertia ixx="0.034351" ixy="0" ixz="0.000223034" iyy="0.0303122" iyz="-8.37542e-05" izz="0.0143771"/>
    </inertial>
    <visual name="pelvis_shell">
      <origin xyz="0.0065 0 0.1735" rpy="0 0 0"/>
      <geometry><box size="0.171 0.24 0.327"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="pelvis_shell">
      <origin xyz="0.0065 0 0.1735" rpy="0 0 0"/>
      <geometry><box size="0.171 0.24 0.327"/></geometry>
    </collision>
  </link>
  <joint name="HipPitch" type="revolute">
    <parent link="Pelvis"/>
    <child link="Hip"/>
    <origin xyz="0 0 0.268" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.03847" upper="1.03847" effort="19.787" velocity="2.93276"/>
  </joint>
  <!-- Frame at the HipPitch axis, 0.602 m (S1 frame is 0.079 m higher, at HipRoll). -->
  <link name="Hip">
    <inertial>
      <origin xyz="0.00032 0 0.01861" rpy="0 0 0"/>
      <mass value="1.02338"/>
      <inertia ixx="0.00502422" ixy="0" ixz="-2.54911e-05" iyy="0.00640971" iyz="0.000159449" izz="0.00441082"/>
    </inertial>
    <visual name="hip_shell">
      <origin xyz="0.001 0 0.018" rpy="0 0 0"/>
      <geometry><box size="0.164 0.098 0.212"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="hip_shell">
      <origin xyz="0.001 0 0.018" rpy="0 0 0"/>
      <geometry><box size="0.164 0.098 0.212"/></geometry>
    </collision>
  </link>
  <joint name="HipRoll" type="revolute">
    <parent link="Hip"/>
    <child link="torso"/>
    <origin xyz="-2e-05 0 0.079" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.514872" upper="0.514872" effort="10.1884" velocity="2.27032"/>
  </joint>
  <!-- Frame at the HipRoll axis, 0.681 m (S1 torso frame is 0.139 m higher). -->
  <link name="torso">
    <inertial>
      <origin xyz="0.00322 0 0.12871" rpy="0 0 0"/>
      <mass value="3.99533"/>
      <inertia ixx="0.0452761" ixy="0" ixz="0.00499091" iyy="0.0432702" iyz="-0.000266886" izz="0.0258881"/>
    </inertial>
    <visual name="torso_shell">
      <origin xyz="0.0045 0 0.1555" rpy="0 0 0"/>
      <geometry><cylinder radius="0.145" length="0.305"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="torso_shell">
      <origin xyz="0.0045 0 0.1555" rpy="0 0 0"/>
      <geometry><cylinder radius="0.145" length="0.305"/></geometry>
    </collision>
  </link>
  <joint name="HeadYaw" type="revolute">
    <parent link="torso"/>
    <child link="Neck"/>
    <origin xyz="-0.038 0 0.3089" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.08567" upper="2.08567" effort="5.428" velocity="7.33998"/>
  </joint>
  <link name="Neck">
    <inertial>
      <origin xyz="-0.00207 0 -0.02636" rpy="0 0 0"/>
      <mass value="0.27391"/>
      <inertia ixx="0.000343501" ixy="0" ixz="-1.88563e-05" iyy="0.000493898" iyz="2.09863e-06" izz="0.000215252"/>
    </inertial>
    <visual name="neck">
      <origin xyz="0 0 0.004" rpy="0 0 0"/>
      <geometry><cylinder radius="0.033" length="0.062"/></geometry>
      <material name="grey"/>
    </visual>
    <collision name="neck">
      <origin xyz="0 0 0.004" rpy="0 0 0"/>
      <geometry><cylinder radius="0.033" length="0.062"/></geometry>
    </collision>
  </link>
  <joint name="HeadPitch" type="revolute">
    <parent link="Neck"/>
    <child link="Head"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.706858" upper="0.637045" effort="2.666" velocity="9.22756"/>
  </joint>
  <link name="Head">
    <inertial>
      <origin xyz="0.00312 0 0.11152" rpy="0 0 0"/>
      <mass value="1.51893"/>
      <inertia ixx="0.00597209" ixy="0" ixz="0.000125138" iyy="0.0059054" iyz="4.3428e-07" izz="0.00570374"/>
    </inertial>
    <visual name="head">
      <origin xyz="0.0035 0 0.112" rpy="0 0 0"/>
      <geometry><sphere radius="0.105"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="head">
      <origin xyz="0.0035 0 0.112" rpy="0 0 0"/>
      <geometry><sphere radius="0.105"/></geometry>
    </collision>
  </link>
  <!-- Left arm (S1 offsets; shoulder z +0.139 for the re-rooted torso frame, as in S2). -->
  <joint name="LShoulderPitch" type="revolute">
    <parent link="torso"/>
    <child link="LShoulder"/>
    <origin xyz="-0.057 0.14974 0.22582" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.08567" upper="2.08567" effort="5.428" velocity="7.33998"/>
  </joint>
  <link name="LShoulder">
    <inertial>
      <origin xyz="0.00018 -0.01856 0.00099" rpy="0 0 0"/>
      <mass value="0.3125"/>
      <inertia ixx="0.000361198" ixy="-1.98347e-06" ixz="6.35907e-07" iyy="0.000137229" iyz="-5.68878e-06" izz="0.000399194"/>
    </inertial>
    <visual name="shoulder">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.042"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="shoulder">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.042"/></geometry>
    </collision>
  </link>
  <joint name="LShoulderRoll" type="revolute">
    <parent link="LShoulder"/>
    <child link="LBicep"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.00872665" upper="1.56207" effort="2.666" velocity="9.22756"/>
  </joint>
  <link name="LBicep">
    <inertial>
      <origin xyz="0.08151 0.01284 -0.01017" rpy="0 0 0"/>
      <mass value="0.50527"/>
      <inertia ixx="0.000500872" ixy="-3.55918e-05" ixz="8.51263e-05" iyy="0.00126284" iyz="9.06813e-06" izz="0.00115718"/>
    </inertial>
    <visual name="upper_arm">
      <origin xyz="0.0725 0.014 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.042" length="0.205"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="upper_arm">
      <origin xyz="0.0725 0.014 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.042" length="0.205"/></geometry>
    </collision>
  </link>
  <joint name="LElbowYaw" type="revolute">
    <parent link="LBicep"/>
    <child link="LElbow"/>
    <origin xyz="0.1812 0.015 0.00013" rpy="0 -0.157079 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.08567" upper="2.08567" effort="5.428" velocity="7.33998"/>
  </joint>
  <link name="LElbow">
    <inertial>
      <origin xyz="-0.02297 -0.00019 0.00119" rpy="0 0 0"/>
      <mass value="0.27495"/>
      <inertia ixx="0.000122971" ixy="9.86024e-07" ixz="-2.55838e-05" iyy="0.000331766" iyz="-1.98925e-06" izz="0.000303047"/>
    </inertial>
    <visual name="elbow">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.033"/></geometry>
      <material name="grey"/>
    </visual>
    <collision name="elbow">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.033"/></geometry>
    </collision>
  </link>
  <joint name="LElbowRoll" type="revolute">
    <parent link="LElbow"/>
    <child link="LForeArm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.56207" upper="-0.00872665" effort="2.666" velocity="9.22756"/>
  </joint>
  <link name="LForeArm">
    <inertial>
      <origin xyz="0.0593 0.00271 -0.01014" rpy="0 0 0"/>
      <mass value="0.16579"/>
      <inertia ixx="0.00156513" ixy="1.47517e-05" ixz="-6.05746e-05" iyy="0.00173219" iyz="-1.7619e-07" izz="0.000273081"/>
    </inertial>
    <visual name="forearm_proximal">
      <origin xyz="0.0445 0 -0.001" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.036" length="0.081"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="forearm_proximal">
      <origin xyz="0.0445 0 -0.001" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.036" length="0.081"/></geometry>
    </collision>
  </link>
  <joint name="LWristYaw" type="revolute">
    <parent link="LForeArm"/>
    <child link="l_wrist"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.82387" upper="1.82387" effort="0.2014" velocity="17.3835"/>
  </joint>
  <!-- Distal forearm + palm; fingers are not modelled (closed fist box). -->
  <link name="l_wrist">
    <inertial>
      <origin xyz="0.03536 -0.00072 -0.00207" rpy="0 0 0"/>
      <mass value="0.27555"/>
      <inertia ixx="0.000151643" ixy="1.06629e-05" ixz="2.89509e-06" iyy="0.000431099" iyz="-3.13715e-06" izz="0.000456172"/>
    </inertial>
    <visual name="forearm_distal">
      <origin xyz="-0.022 0 0.001" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.035" length="0.084"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="forearm_distal">
      <origin xyz="-0.022 0 0.001" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.035" length="0.084"/></geometry>
    </collision>
    <visual name="palm">
      <origin xyz="0.057 -0.002 0.001" rpy="0 0 0"/>
      <geometry><box size="0.074 0.088 0.07"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="palm">
      <origin xyz="0.057 -0.002 0.001" rpy="0 0 0"/>
      <geometry><box size="0.074 0.088 0.07"/></geometry>
    </collision>
    <visual name="fist">
      <origin xyz="0.08 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.04 0.07 0.03"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="fist">
      <origin xyz="0.08 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.04 0.07 0.03"/></geometry>
    </collision>
  </link>
  <!-- Hand opening actuator (normalised 0 closed .. 1 open, not an angle); S1 child l_gripper, S2 renames it l_hand. -->
  <joint name="LHand" type="revolute">
    <parent link="l_wrist"/>
    <child link="l_hand"/>
    <origin xyz="0.025 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.02" upper="0.98" effort="0.144" velocity="12.56"/>
  </joint>
  <link name="l_hand">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.002"/>
      <inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/>
    </inertial>
  </link>
  <!-- qibullet (S2) grasp/tool frame. -->
  <joint name="LGripper" type="fixed">
    <parent link="l_wrist"/>
    <child link="l_gripper"/>
    <origin xyz="0.07 0 -0.0180232" rpy="-3.14 0 -1.57"/>
  </joint>
  <link name="l_gripper"/>
  <!-- psps-bench: where the spoon handle is held (see README.md and notes/geometry.md). -->
  <joint name="SpoonMount" type="fixed">
    <parent link="l_wrist"/>
    <child link="spoon_mount"/>
    <origin xyz="0.08 0 -0.02" rpy="0 -0.349066 -0.523599"/>
  </joint>
  <link name="spoon_mount"/>
  <!-- psps-bench: the spoon bowl centre; +Z = bowl opening, +X = along the handle away from the hand. -->
  <joint name="SpoonBowl" type="fixed">
    <parent link="spoon_mount"/>
    <child link="spoon_bowl"/>
    <origin xyz="0.15 0 -0.03" rpy="0 0 0"/>
  </joint>
  <link name="spoon_bowl"/>
  <!-- Right arm (S1 offsets; shoulder z +0.139 for the re-rooted torso frame, as in S2). -->
  <joint name="RShoulderPitch" type="revolute">
    <parent link="torso"/>
    <child link="RShoulder"/>
    <origin xyz="-0.057 -0.14974 0.22582" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.08567" upper="2.08567" effort="5.428" velocity="7.33998"/>
  </joint>
  <link name="RShoulder">
    <inertial>
      <origin xyz="0.00018 0.01856 0.00099" rpy="0 0 0"/>
      <mass value="0.3125"/>
      <inertia ixx="0.000361198" ixy="1.98347e-06" ixz="6.35907e-07" iyy="0.000137229" iyz="5.68878e-06" izz="0.000399194"/>
    </inertial>
    <visual name="shoulder">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.042"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="shoulder">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.042"/></geometry>
    </collision>
  </link>
  <joint name="RShoulderRoll" type="revolute">
    <parent link="RShoulder"/>
    <child link="RBicep"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.56207" upper="-0.00872665" effort="2.666" velocity="9.22756"/>
  </joint>
  <link name="RBicep">
    <inertial>
      <origin xyz="0.08151 -0.01284 -0.01017" rpy="0 0 0"/>
      <mass value="0.50527"/>
      <inertia ixx="0.000500872" ixy="3.55918e-05" ixz="8.51263e-05" iyy="0.00126284" iyz="-9.06813e-06" izz="0.00115718"/>
    </inertial>
    <visual name="upper_arm">
      <origin xyz="0.0725 -0.014 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.042" length="0.205"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="upper_arm">
      <origin xyz="0.0725 -0.014 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.042" length="0.205"/></geometry>
    </collision>
  </link>
  <joint name="RElbowYaw" type="revolute">
    <parent link="RBicep"/>
    <child link="RElbow"/>
    <origin xyz="0.1812 -0.015 0.00013" rpy="0 -0.157079 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.08567" upper="2.08567" effort="5.428" velocity="7.33998"/>
  </joint>
  <link name="RElbow">
    <inertial>
      <origin xyz="-0.02297 0.00019 0.00119" rpy="0 0 0"/>
      <mass value="0.27495"/>
      <inertia ixx="0.000122971" ixy="-9.86024e-07" ixz="-2.55838e-05" iyy="0.000331766" iyz="1.98925e-06" izz="0.000303047"/>
    </inertial>
    <visual name="elbow">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.033"/></geometry>
      <material name="grey"/>
    </visual>
    <collision name="elbow">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.033"/></geometry>
    </collision>
  </link>
  <joint name="RElbowRoll" type="revolute">
    <parent link="RElbow"/>
    <child link="RForeArm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.00872665" upper="1.56207" effort="2.666" velocity="9.22756"/>
  </joint>
  <link name="RForeArm">
    <inertial>
      <origin xyz="0.0593 -0.00271 -0.01014" rpy="0 0 0"/>
      <mass value="0.16579"/>
      <inertia ixx="0.00156513" ixy="-1.47517e-05" ixz="-6.05746e-05" iyy="0.00173219" iyz="1.7619e-07" izz="0.000273081"/>
    </inertial>
    <visual name="forearm_proximal">
      <origin xyz="0.0445 0 -0.001" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.036" length="0.081"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="forearm_proximal">
      <origin xyz="0.0445 0 -0.001" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.036" length="0.081"/></geometry>
    </collision>
  </link>
  <joint name="RWristYaw" type="revolute">
    <parent link="RForeArm"/>
    <child link="r_wrist"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.82387" upper="1.82387" effort="0.2014" velocity="17.3835"/>
  </joint>
  <!-- Distal forearm + palm; fingers are not modelled (closed fist box). -->
  <link name="r_wrist">
    <inertial>
      <origin xyz="0.03536 0.00072 -0.00207" rpy="0 0 0"/>
      <mass value="0.27555"/>
      <inertia ixx="0.000151643" ixy="-1.06629e-05" ixz="2.89509e-06" iyy="0.000431099" iyz="3.13715e-06" izz="0.000456172"/>
    </inertial>
    <visual name="forearm_distal">
      <origin xyz="-0.022 0 0.001" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.035" length="0.084"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="forearm_distal">
      <origin xyz="-0.022 0 0.001" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.035" length="0.084"/></geometry>
    </collision>
    <visual name="palm">
      <origin xyz="0.057 0.002 0.001" rpy="0 0 0"/>
      <geometry><box size="0.074 0.088 0.07"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="palm">
      <origin xyz="0.057 0.002 0.001" rpy="0 0 0"/>
      <geometry><box size="0.074 0.088 0.07"/></geometry>
    </collision>
    <visual name="fist">
      <origin xyz="0.08 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.04 0.07 0.03"/></geometry>
      <material name="white"/>
    </visual>
    <collision name="fist">
      <origin xyz="0.08 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.04 0.07 0.03"/></geometry>
    </collision>
  </link>
  <!-- Hand opening actuator (normalised 0 closed .. 1 open, not an angle); S1 child l_gripper, S2 renames it l_hand. -->
  <joint name="RHand" type="revolute">
    <parent link="r_wrist"/>
    <child link="r_hand"/>
    <origin xyz="0.025 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.02" upper="0.98" effort="0.144" velocity="12.56"/>
  </joint>
  <link name="r_hand">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.002"/>
      <inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/>
    </inertial>
  </link>
  <!-- qibullet (S2) grasp/tool frame. -->
  <joint name="RGripper" type="fixed">
    <parent link="r_wrist"/>
    <child link="r_gripper"/>
    <origin xyz="0.07 0 -0.0180232" rpy="3.14 0 1.57"/>
  </joint>
  <link name="r_gripper"/>
</robot>
