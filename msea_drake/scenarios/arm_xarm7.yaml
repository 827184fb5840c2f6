# The arm experiment on a UFactory xArm7 (7 joints, 11.3 kg), the model of
# example-robot-data (pip install 'msea_drake[robots]'). Only what differs
# from arm.yaml is listed; docs/robots.md explains each key.
extends: arm.yaml
name: arm_xarm7
robot:
  model: package://example-robot-data/robots/xarm_description/urdf/xarm7.urdf
  tcp_frame: link7                 # the flange (the model has no tool frame)
  base_position_m: [0.0, 0.0, 0.0]
  base_rpy_rad: [0.0, 0.0, 0.0]
  home_position_rad: [0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0]   # TCP above the table, down
  collision: convex_hull           # its STL collision meshes, as convex hulls
task:
  # arm.yaml's nominal 4 N m s/rad, the value all eight seeds were judged at
  # (docs/arms_judged.md). The model's cap would give 1.55 (docs/robots.md, "Gains
  # from the model"): the claims hold with it on seeds 0-7 too (worst MSEA/IC
  # peak 0.303, closing speed 0.412), but the docs' tables were judged at 4.0.
  rotational_damping_N_m_s_per_rad: 4.0
msea:
  # Remark 5's exteroception-adjusted E_max over the perception range d_P: without
  # it the return to Stage I next to the hand springs this heavier arm back into
  # it (docs/robots.md, "The catch-up after Stage II").
  proximity_energy_range_m: 0.3
