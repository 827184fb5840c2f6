<?xml version="1.0"?>
<!--
  Franka Emika Panda (7 DOF) with a fixed Franka Hand, written for msea_drake.
  It loads offline: no mesh files, no package URIs. All numbers are published
  facts; the collision and visual shapes are our own capsules.

  Sources:
  - Kinematics (joint frames, modified Denavit-Hartenberg after Craig:
    a = 0, 0, 0, 0.0825, -0.0825, 0, 0.088 m; d = 0.333, 0, 0.316, 0, 0.384,
    0, 0 m; alpha = 0, -pi/2, pi/2, pi/2, -pi/2, pi/2, pi/2; flange
    d = 0.107 m) and the joint limits (position, velocity 2.175 / 2.61 rad/s,
    torque 87 / 12 N m): Franka Emika, "Robot and interface specifications",
    Franka Control Interface documentation (frankaemika.github.io/docs,
    control_parameters). The joint frames below equal the DH frames, written
    as URDF origins (translation, then roll about x).
  - Link 1-7 inertial parameters (mass, centre of mass in the link frame,
    inertia about the centre of mass, axes parallel to the link frame):
    C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca, "Dynamic
    Identification of the Franka Emika Panda Robot With Retrieval of Feasible
    Parameters Using Penalty-Based Optimization", IEEE Robotics and
    Automation Letters 4(4), 4147-4154, 2019, supplementary material,
    Tables VIII-IX. Link 1's centre-of-mass z and its x/y inertias do not
    enter the dynamics (link 1 only turns about its z axis).
  - Hand: mass 0.73 kg, centre of mass (-0.01, 0, 0.03) m from the flange,
    inertia diag(0.001, 0.0025, 0.0017) kg m^2 (Franka's default end-effector
    parameters, FCI documentation), mounted at -45 deg about the flange z
    axis; TCP 0.1034 m beyond the flange (Franka's EE frame for the hand).
  - Link 0 (welded base; it only adds to the total mass): 0.629769 kg, the
    value of Franka's franka_description package.

  Deviations: the fingers are fixed (part of panda_hand, no finger joints);
  rotor (reflected motor) inertia, joint friction and damping are left out,
  so the plant is the rigid-body model of Gaz et al. without their friction
  model. Collision geometry: 13 capsules (one or two per link) sized to
  enclose the links of the real arm; the visuals are the same capsules.
  msea_drake.diagrams.arm_scene can swap in the real meshes for
  display when the optional package example-robot-data is installed.

  Actuation: one <transmission> per joint, so the plant has 7 actuators in
  joint order; the effort limits clamp the actuation input.
-->
<robot name="panda" xmlns:drake="http://drake.mit.edu">

  <material name="panda_white"><color rgba="0.92 0.92 0.92 1"/></material>
  <material name="panda_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.041018 -0.00014 0.049974" rpy="0 0 0"/>
      <mass value="0.629769"/>
      <inertia ixx="0.00315" ixy="8.2904e-07" ixz="0.00015" iyy="0.00388" iyz="8.2299e-06" izz="0.004285"/>
    </inertial>
    <visual name="panda_link0_base">
      <origin xyz="-0.035 0 0.07" rpy="0 1.5707963267948966 0"/>
      <geometry><drake:capsule radius="0.09" length="0.07"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_link0_base">
      <origin xyz="-0.035 0 0.07" rpy="0 1.5707963267948966 0"/>
      <geometry><drake:capsule radius="0.09" length="0.07"/></geometry>
    </collision>
  </link>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.003875 0.002081 0.0" rpy="0 0 0"/>
      <mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/>
    </inertial>
    <visual name="panda_link1_column">
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <geometry><drake:capsule radius="0.06" length="0.16"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="panda_link1_shoulder">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><drake:capsule radius="0.06" length="0.14"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_link1_column">
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <geometry><drake:capsule radius="0.06" length="0.16"/></geometry>
    </collision>
    <collision name="panda_link1_shoulder">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><drake:capsule radius="0.06" length="0.14"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link2">
    <inertial>
      <origin xyz="-0.003141 -0.02872 0.003495" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/>
    </inertial>
    <visual name="panda_link2_upper_arm">
      <origin xyz="0 -0.07 0" rpy="1.5707963267948966 0 0"/>
      <geometry><drake:capsule radius="0.06" length="0.14"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_link2_upper_arm">
      <origin xyz="0 -0.07 0" rpy="1.5707963267948966 0 0"/>
      <geometry><drake:capsule radius="0.06" length="0.14"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.027518 0.039252 -0.066502" rpy="0 0 0"/>
      <mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
    </inertial>
    <visual name="panda_link3_upper_arm">
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <geometry><drake:capsule radius="0.06" length="0.12"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="panda_link3_elbow">
      <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><drake:capsule radius="0.058" length="0.112"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_link3_upper_arm">
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <geometry><drake:capsule radius="0.06" length="0.12"/></geometry>
    </collision>
    <collision name="panda_link3_elbow">
      <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><drake:capsule radius="0.058" length="0.112"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05317 0.104419 0.027454" rpy="0 0 0"/>
      <mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/>
    </inertial>
    <visual name="panda_link4_forearm_base">
      <origin xyz="-0.0825 0.035 0" rpy="1.5707963267948966 0 0"/>
      <geometry><drake:capsule radius="0.058" length="0.07"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_link4_forearm_base">
      <origin xyz="-0.0825 0.035 0" rpy="1.5707963267948966 0 0"/>
      <geometry><drake:capsule radius="0.058" length="0.07"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.011953 0.041065 -0.038437" rpy="0 0 0"/>
      <mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/>
    </inertial>
    <visual name="panda_link5_forearm">
      <origin xyz="0 0.015 -0.19" rpy="0 0 0"/>
      <geometry><drake:capsule radius="0.06" length="0.05"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="panda_link5_forearm_rod">
      <origin xyz="0 0.085 -0.1025" rpy="0 0 0"/>
      <geometry><drake:capsule radius="0.037" length="0.115"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="panda_link5_wrist">
      <origin xyz="0 0.075 0.005" rpy="1.5707963267948966 0 0"/>
      <geometry><drake:capsule radius="0.056" length="0.01"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_link5_forearm">
      <origin xyz="0 0.015 -0.19" rpy="0 0 0"/>
      <geometry><drake:capsule radius="0.06" length="0.05"/></geometry>
    </collision>
    <collision name="panda_link5_forearm_rod">
      <origin xyz="0 0.085 -0.1025" rpy="0 0 0"/>
      <geometry><drake:capsule radius="0.037" length="0.115"/></geometry>
    </collision>
    <collision name="panda_link5_wrist">
      <origin xyz="0 0.075 0.005" rpy="1.5707963267948966 0 0"/>
      <geometry><drake:capsule radius="0.056" length="0.01"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.060149 -0.014117 -0.010517" rpy="0 0 0"/>
      <mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/>
    </inertial>
    <visual name="panda_link6_wrist">
      <origin xyz="0.044 0.01 0" rpy="0 1.5707963267948966 0"/>
      <geometry><drake:capsule radius="0.06" length="0.088"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_link6_wrist">
      <origin xyz="0.044 0.01 0" rpy="0 1.5707963267948966 0"/>
      <geometry><drake:capsule radius="0.06" length="0.088"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12"/>
  </joint>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.010517 -0.004252 0.061597" rpy="0 0 0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
    </inertial>
    <visual name="panda_link7_flange">
      <origin xyz="0.01 0.01 0.0725" rpy="0 0 0"/>
      <geometry><drake:capsule radius="0.07" length="0.025"/></geometry>
      <material name="panda_grey"/>
    </visual>
    <collision name="panda_link7_flange">
      <origin xyz="0.01 0.01 0.0725" rpy="0 0 0"/>
      <geometry><drake:capsule radius="0.07" length="0.025"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <!-- Flange (Franka's frame F): 0.107 m along z of link 7. -->
  <link name="panda_link8"/>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="panda_hand">
    <inertial>
      <origin xyz="-0.01 0 0.03" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0017"/>
    </inertial>
    <visual name="panda_hand_palm">
      <origin xyz="0 0 0.02" rpy="1.5707963267948966 0 0"/>
      <geometry><drake:capsule radius="0.04" length="0.14"/></geometry>
      <material name="panda_grey"/>
    </visual>
    <visual name="panda_hand_fingers">
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><drake:capsule radius="0.02" length="0.02"/></geometry>
      <material name="panda_grey"/>
    </visual>
    <collision name="panda_hand_palm">
      <origin xyz="0 0 0.02" rpy="1.5707963267948966 0 0"/>
      <geometry><drake:capsule radius="0.04" length="0.14"/></geometry>
    </collision>
    <collision name="panda_hand_fingers">
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><drake:capsule radius="0.02" length="0.02"/></geometry>
    </collision>
  </link>
  <!-- The hand is mounted rotated by -45 deg about the flange z axis. -->
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <!-- Tool centre point (Franka's frame EE for the hand): 0.1034 m beyond the
       flange, between the fingertips. -->
  <link name="panda_tcp"/>
  <joint name="panda_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
  <transmission name="panda_transmission1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint1">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="panda_motor1">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="panda_transmission2">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint2">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="panda_motor2">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="panda_transmission3">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint3">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="panda_motor3">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="panda_transmission4">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint4">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="panda_motor4">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="panda_transmission5">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint5">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="panda_motor5">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="panda_transmission6">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint6">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="panda_motor6">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="panda_transmission7">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="panda_joint7">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="panda_motor7">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
</robot>
