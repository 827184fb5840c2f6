name: "arm_push"
duration_s: 1.9
seed: 3408540988
robot:
  model: "package://msea_drake/panda.urdf"
  tcp_frame: "panda_tcp"
  tcp_offset_m: [0.0, 0.0, 0.0]
  base_position_m: [0.0, 0.0, 0.0]
  base_rpy_rad: [0.0, 0.0, 0.0]
  home_position_rad: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
  torque_limits_N_m: null
  velocity_limits_rad_per_s: null
  collision: "convex_hull"
  locked_joints_rad: []
  mass_kg: 3.0
  max_force_N: 100.0
  max_jerk_m_per_s3: 6500.0
  control_period_s: 0.001
sensor:
  noise_sigma_m: 0.0027947862817022605
  dropout_probability: 0.09058906308546848
  closest_pair_search: "sensor_period"
  kind: "geometry"
  camera:
    width_px: 320
    height_px: 240
    fov_y_rad: 0.9
    position_m: null
    target_m: null
    min_depth_m: 0.1
    max_depth_m: 4.0
    noise_sigma_m: 0.0012
    noise_quadratic_per_m: 0.0019
    noise_reference_depth_m: 0.4
    dropout_probability: 0.0
    latency_s: 0.0
    mislabel_probability: 0.0
    self_filter_margin_m: null
    min_points: 5
    max_points_per_part: 4000
    range_model: "capsule"
    fit_min_points: 30
    bubble_shape: "perceived"
    unseen_human_speed_m_per_s: 2.0
    min_label_neighbors: 0
    label_neighbor_depth_step_m: null
    deprojection: "numpy"
estimator:
  sample_period_s: 0.029981795646690193
  window_size: 5
  noise_sigma_floor_m: 0.002
  perception_range_m: 0.3
  mode: "line_fit"
  max_sample_age_s: 0.03
  unseen_human_speed_m_per_s: 2.0
obstacle:
  bubble:
    nominal_bubble_m: 0.02
    speed_reference_m_per_s: 1.0
    sample_period_reference_s: 0.1
    obstacle_mass_kg: null
    mass_reference_kg: 1.0
    obstacle_curvature_per_m: null
    curvature_reference_per_m: 100.0
    obstacle_stiffness_n_per_m: null
    stiffness_reference_n_per_m: 100000.0
    frontal_impact_gain: 1.0
    default_meeting_angle_rad: 3.141592653589793
    unknown_closing_speed_m_per_s: 3.0
ic:
  stiffness_N_per_m: 1000.0
  damping_N_s_per_m: 100.0
sea:
  stiffness_N_per_m: 1000.0
  energy_limit_J: 1.0
  power_limit_W: 2.0
msea:
  free_motion_stiffness_N_per_m: 6000.0
  contact_stiffness_N_per_m: 1000.0
  max_energy_J: 10.0
  safe_energy_J: 0.10221503346566123
  safe_power_W: 0.8683630868081151
  damping_saturation_N_s_per_m: 400.0
  initial_tank_state: 2.0
  min_tank_energy_J: 0.05
  max_tank_energy_J: null
  min_braking_time_s: 0.05
  stiffness_blend_time_s: 0.2
  braking_plan_mode: "exact"
  stiffness_ramp_target: "handover"
  proximity_energy_range_m: 0.0
  push_response: "yield"
  push_memory_s: 0.2
  keep_out_regions: ["skull", "face", "neck"]
  keep_out_energy_J: 0.001
  switching:
    distance_margin_m: 0.02
    force_margin_N: 0.5
    min_dwell_s: 0.05
    repeat_hold_s: 0.5
scene:
  human_path:
    hand_retracted_position_m: [0.5, 0.35, 0.29]
    hand_extended_position_m: [0.5, -0.04, 0.29]
    period_s: 1.716158934841145
    phase_rad: 0.0
  human_hold_stiffness_N_per_m: 2729.489398781033
  human_parts: []
  human_table_contact: false
  contact_model: "hydroelastic_with_fallback"
  discrete_contact_approximation: "lagged"
  hunt_crossley_dissipation_s_per_m: 0.2
  friction_coefficient: 0.2
  robot_resolution_hint_m: 0.005
  human_resolution_hint_m: 0.01
  table_size_m: [1.2, 1.2, 0.04]
  table_center_xy_m: [0.3, 0.0]
  sensor_broadphase_distance_m: null
reference:
  center_m: [0.5, 0.0, 0.27]
  amplitude_m: [0.0, 0.0, 0.0]
  angular_frequency_rad_per_s: [0.0, 3.141592653589793, 6.283185307179586]
  phase_rad: [0.0, -1.5707963267948966, -1.5707963267948966]
  orientation_rpy_rad: [3.141592653589793, 0.0, 1.5707963267948966]
  hold_after_s: null
task:
  stiffness_N_per_m: 1000.0
  damping_N_s_per_m: 100.0
  rotational_stiffness_N_m_per_rad: 60.0
  rotational_damping_N_m_s_per_rad: 4.0
  posture_stiffness_N_m_per_rad: 5.0
  posture_damping_N_m_s_per_rad: 2.0
  orthogonal_law: "sea"
  neighbour_guard:
    enabled: true
    range_m: 0.1
    touch_speed_m_per_s: 0.05
    approach_time_s: 0.1
    response_time_s: 0.005
    limit_press: true
    touch_gap_m: 0.002
ssm:
  reaction_time_s: 0.1
  deceleration_m_per_s2: 10.0
  intrusion_distance_m: 0.0
  sensor_uncertainty_m: 0.006
  robot_uncertainty_m: 0.0
  max_speed_m_per_s: 10.0
  control_period_s: 0.001
  stiffness_N_per_m: 1000.0
  damping_N_s_per_m: 100.0
  max_rate_increase_per_s: 2.0
  human_speed_margin_m_per_s: 0.19
pfl:
  force_limit_fraction: 1.0
  relative_speed: false
case: "push"
