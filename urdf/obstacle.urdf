<?xml version="1.0"?>
<!--
  Obstacle of the paper's Section V: a body on its own prismatic joint along
  world x whose left face (the face the robot touches) is at x_O.

  The joint origin sits at a reference position x_ref (default 2.5 m, the
  path offset), so the joint coordinate is q_O = x_O - x_ref, NOT x_O. Reason:
  the plant's implicit PD enters Drake's SAP-family contact solvers as a
  constraint, and with a large |q_O| at rest the rounding noise of the PD
  impulse (~ eps |q_O| p dt) stays above the solver's absolute tolerance, so it
  fails to converge once the obstacle is still (measured: a pushed and
  released static obstacle at q_O = 2.5 m with p = 1e7 N/m failed after
  ~0.6 s; at q_O = 0 it never did).

  Drake has no kinematic bodies, so the prescribed path x_O(t) is imposed by
  the plant's implicit PD on the actuator (stiff gains below), fed a desired
  state [q_O, qdot_O] on plant.get_desired_state_input_port(obstacle). The
  effort limit is large so that the PD is never saturated.

  Collision geometry (registered in code with its contact properties by
  msea_drake.scenes.slider.world): a 1 m cube whose left face is at x_O, so
  against the robot's sphere the signed distance is exactly x_O - x_R.

  The numbers below are the defaults (m_O = 5 kg); msea_drake.scenes.slider.world
  rewrites mass, joint origin and PD gains before parsing.
-->
<robot name="obstacle" xmlns:drake="http://drake.mit.edu">
  <link name="world"/>
  <link name="obstacle_body">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="5.0"/>
      <!-- Solid cube, m a^2 / 6 about its centre; irrelevant along x. -->
      <inertia ixx="0.8333333333333334" ixy="0" ixz="0" iyy="0.8333333333333334" iyz="0" izz="0.8333333333333334"/>
    </inertial>
    <visual name="obstacle_visual">
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="1.0 1.0 1.0"/>
      </geometry>
      <material name="obstacle_orange">
        <color rgba="0.9 0.5 0.1 0.8"/>
      </material>
    </visual>
  </link>
  <joint name="obstacle_x" type="prismatic">
    <parent link="world"/>
    <child link="obstacle_body"/>
    <origin xyz="2.5 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="1000000.0"/>
  </joint>
  <transmission name="obstacle_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="obstacle_x">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="obstacle_actuator">
      <drake:controller_gains p="10000000.0" d="10000.0"/>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
</robot>
