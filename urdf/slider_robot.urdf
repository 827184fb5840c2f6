<?xml version="1.0"?>
<!--
  One-DOF robot of the paper's Section V (eqs. (1)-(3)): a body of mass m_R on a
  prismatic joint along world x. The joint position is x_R, the x coordinate of
  the robot's contact point (its front, facing the obstacle on its right).
  Gravity acts along -z, across the joint, so it never enters the x motion.

  Collision geometry (registered in code with its contact properties by
  msea_drake.scenes.slider.world, so point or hydroelastic contact can be
  chosen per scenario): with point contact a sphere of radius r = 0.5 m whose centre sits at
  x_R - r, so its front point is exactly x_R. Against the obstacle's 1 m cube
  the signed distance is exactly x_O - x_R (sphere-box is an analytic query),
  and the contact normal stays exactly -x on the robot while the penetration
  is below r + 0.5 m = 1.0 m (= F_m / k_m at the defaults): beyond that the
  sphere centre would be nearer another face of the cube.

  With hydroelastic contact, a rigid 0.5 m cube whose front face is at x_R.

  The numbers below are the defaults: m_R = 1 kg, F_m = 100 N (the effort
  limit, which the discrete plant enforces on the actuation).
  msea_drake.scenes.slider.world rewrites mass, inertia and effort limit
  from its SliderSceneConfig before parsing.
-->
<robot name="slider_robot" xmlns:drake="http://drake.mit.edu">
  <link name="world"/>
  <link name="robot_body">
    <inertial>
      <origin xyz="-0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <!-- Solid sphere, 2/5 m r^2 about its centre; irrelevant along x. -->
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <visual name="robot_visual">
      <origin xyz="-0.5 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.5"/>
      </geometry>
      <material name="robot_blue">
        <color rgba="0.2 0.4 0.9 1.0"/>
      </material>
    </visual>
  </link>
  <joint name="robot_x" type="prismatic">
    <parent link="world"/>
    <child link="robot_body"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="100.0"/>
  </joint>
  <transmission name="robot_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="robot_x">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="robot_actuator">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
</robot>
