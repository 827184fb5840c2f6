# The arm experiment on a Unitree z1 (6 joints and a gripper, 5.2 kg), the model
# of example-robot-data (pip install 'msea_drake[robots]'). Only what differs
# from arm.yaml is listed; docs/arms_judged.md explains each value.
extends: arm.yaml
name: arm_z1
robot:
  model: package://example-robot-data/robots/z1_description/urdf/z1.urdf
  tcp_frame: gripperStator         # the gripper's base; its x axis points along the jaws
  # The reference is for the middle of the gripper's underside, the point that
  # plays the Panda's fingertip TCP: 8 cm along the jaws, 3.6 cm below their axis.
  tcp_offset_m: [0.08, 0.0, -0.036]
  base_position_m: [0.0, 0.0, 0.0]
  base_rpy_rad: [0.0, 0.0, 0.0]
  home_position_rad: [0.0, 2.07, -1.44, -0.62, 0.0, 0.0]   # gripper horizontal, above the table
  locked_joints_rad: {jointGripper: 0.0}   # the gripper closed (its upper limit); not in q
  collision: convex_hull           # its STL collision meshes, as convex hulls
reference:
  # Gripper horizontal, jaws along +x: the wrist's limits (joint4 +-87 deg,
  # joint5 +-77 deg) let it point down only within 0.3 m of the base.
  orientation_rpy_rad: [0.0, 0.0, 0.0]
task:
  # The discrete damper's limit: B_r T_R / I_min <= 0.5, I_min = 0.76 g m^2. With
  # arm.yaml's 4 N m s/rad (5.3) the gripper swings: under IC it met the
  # forearm at 1.04 m/s (seed 0).
  rotational_damping_N_m_s_per_rad: 0.3
msea:
  # Remark 5's exteroception-adjusted E_max over d_P, as on the UR5 and the xArm7
  # (docs/robots.md, "The catch-up after Stage II").
  proximity_energy_range_m: 0.3
