# The arm experiment on a Kinova Jaco 2 (6 joints, two fingers, 4.8 kg), the
# model of example-robot-data (pip install 'msea_drake[robots]'). Only what
# differs from arm.yaml is listed; docs/arms_judged.md explains each value and
# the claims it fails (its 10 g fingertip links lead into the person).
extends: arm.yaml
name: arm_kinova
robot:
  model: package://example-robot-data/robots/kinova_description/robots/kinova.urdf
  tcp_frame: j2s6s200_end_effector   # between the fingertips; its x axis points along the fingers
  base_position_m: [0.0, 0.0, 0.0]
  base_rpy_rad: [0.0, 0.0, 0.0]
  home_position_rad: [4.71, 3.64, 1.84, 0.0, 4.48, 0.0]   # elbow up, fingers down
  collision: convex_hull
reference:
  orientation_rpy_rad: [0.0, 1.5707963267948966, 0.0]   # the frame's x (the fingers) down
task:
  rotational_damping_N_m_s_per_rad: 0.3                 # B_r T_R / I_min = 0.39
msea:
  proximity_energy_range_m: 0.3
