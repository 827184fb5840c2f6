# The arm experiment on a Universal Robots UR5 (6 joints, 20.9 kg), the model
# of example-robot-data (pip install 'msea_drake[robots]'). Only what differs
# from arm.yaml is listed; docs/robots.md explains each key.
extends: arm.yaml
name: arm_ur5
robot:
  model: package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf
  tcp_frame: tool0                 # the flange frame UR's controller reports
  base_position_m: [0.0, 0.0, 0.0]
  base_rpy_rad: [0.0, 0.0, 0.0]
  home_position_rad: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]   # TCP above the table, down
  collision: convex_hull           # its STL collision meshes, as convex hulls
msea:
  # Remark 5's exteroception-adjusted E_max over the perception range d_P: without
  # it the return to Stage I next to the hand springs this heavier arm back into
  # it (docs/robots.md, "The catch-up after Stage II").
  proximity_energy_range_m: 0.3
