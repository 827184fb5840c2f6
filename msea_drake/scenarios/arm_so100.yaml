# The arm experiment on a SO-ARM100 (5 joints and a jaw, 1.6 kg), the model of
# example-robot-data (pip install 'msea_drake[robots]'). Only what differs from
# arm.yaml is listed; docs/arms_judged.md explains each value.
extends: arm.yaml
name: arm_so100
robot:
  model: package://example-robot-data/robots/so_arm_description/urdf/so100.urdf
  tcp_frame: gripper               # the wrist-roll frame; its -y points along the jaw
  base_position_m: [0.0, 0.0, 0.0]
  # Yaw: the model faces -y, turned to face +x. Roll 6.3 urad: the model writes
  # pi/2 as 1.57079, which tilts its pan axis by that much; with 5 joints the
  # TCP can then not point exactly down away from y = 0 (pose error 2.9e-6).
  base_rpy_rad: [6.326794896649446e-06, 0.0, 1.5707963267948966]
  home_position_rad: [0.0, 1.564, -0.877, 0.543, 0.0]   # jaw down, above the table
  locked_joints_rad: {gripper: 0.0}   # the jaw; not in q
  collision: convex_hull           # its STL collision meshes, as convex hulls
reference:
  # The sweep and the hand's path at 0.4 of arm.yaml's, about the base: 0.35 m
  # of arm reaches 0.2 m out (the same 2 s period: 0.25 m/s at y = 0).
  center_m: [0.2, 0.0, 0.12]
  amplitude_m: [0.0, 0.08, -0.012]
  # Jaw down: the only orientation a pan, three pitch joints and a roll hold
  # at every point of a sweep across y.
  orientation_rpy_rad: [1.5707963267948966, 0.0, 3.141592653589793]
scene:
  human_path:
    hand_retracted_position_m: [0.2, 0.14, 0.116]
    hand_extended_position_m: [0.2, 0.02, 0.116]
task:
  # The discrete damper's limit: B_r T_R / I_min <= 0.5, I_min = 0.065 g m^2 (the
  # 0.1 kg gripper about the roll axis); arm.yaml's 4 N m s/rad gives 62.
  rotational_damping_N_m_s_per_rad: 0.03
msea:
  # Remark 5's exteroception-adjusted E_max over d_P, as on the UR5 and the xArm7
  # (docs/robots.md, "The catch-up after Stage II").
  proximity_energy_range_m: 0.3
