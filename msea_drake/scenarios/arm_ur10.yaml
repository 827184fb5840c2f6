# The arm experiment on a Universal Robots UR10 (6 joints, 32.7 kg), the model
# of example-robot-data (pip install 'msea_drake[robots]'). Only what differs
# from arm.yaml is listed; docs/arms_judged.md explains each value.
extends: arm.yaml
name: arm_ur10
robot:
  model: package://example-robot-data/robots/ur_description/urdf/ur10_robot.urdf
  tcp_frame: tool0                 # the flange frame UR's controller reports
  # 1.18 m of arm: mounted 0.25 m back, so that the sweep lies at 0.63 of its
  # reach (the UR5's 0.5 m is 0.61 of its 0.82 m), not folded over its base.
  base_position_m: [-0.25, 0.0, 0.0]
  base_rpy_rad: [0.0, 0.0, 0.0]
  home_position_rad: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]   # TCP above the table, down
  collision: convex_hull           # its STL collision meshes, as convex hulls
task:
  # The discrete damper's limit: B_r T_R / I_min <= 0.5, I_min = 0.53 g m^2 (the
  # 0.2 kg wrist_3 about its axis); arm.yaml's 4 N m s/rad gives 7.6.
  rotational_damping_N_m_s_per_rad: 0.25
msea:
  # Remark 5's exteroception-adjusted E_max over d_P, as on the UR5 and the xArm7
  # (docs/robots.md, "The catch-up after Stage II").
  proximity_energy_range_m: 0.3
