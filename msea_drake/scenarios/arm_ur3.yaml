# The arm experiment on a Universal Robots UR3 (6 joints, 10.6 kg), the model
# of example-robot-data (pip install 'msea_drake[robots]'). Only what differs
# from arm.yaml is listed; docs/arms_judged.md explains each value.
extends: arm.yaml
name: arm_ur3
robot:
  model: package://example-robot-data/robots/ur_description/urdf/ur3_robot.urdf
  tcp_frame: tool0                 # the flange frame UR's controller reports
  # Its 0.46 m of arm reaches the sweep (0.5 m out) only from 0.3 m away.
  # Mounted across the sweep, facing -x, so that the elbow (offset 0.12 m to
  # the arm's left, as on every UR) is on the side away from the person's arm:
  # from x = 0.2 m facing +x the range sensor's closest point stayed on the
  # elbow, and MSEA lost the sweep (free RMSE 0.32 m) and hit the table.
  base_position_m: [0.8, 0.0, 0.0]
  base_rpy_rad: [0.0, 0.0, 0.0]
  home_position_rad: [3.1416, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]   # TCP above the table, down
  collision: convex_hull           # its STL collision meshes, as convex hulls
task:
  # The discrete damper's limit: B_r T_R / I_min <= 0.5, I_min = 0.91 g m^2 (the
  # 0.35 kg wrist_3 about its axis). arm.yaml's 4 N m s/rad gives 4.4: the wrist
  # spun within 40 ms and the arm folded onto the table.
  rotational_damping_N_m_s_per_rad: 0.4
msea:
  # Remark 5's exteroception-adjusted E_max over d_P, as on the UR5 and the xArm7
  # (docs/robots.md, "The catch-up after Stage II").
  proximity_energy_range_m: 0.3
