# A person who pushes (docs/arm.md, "A person who pushes"; issue 19, case 2): the
# TCP holds still and the hand drives into the finger along -y at about 0.75 m/s,
# pushes it back by up to ~0.1 m and retracts. Everything else is arm.yaml's.
# Keys are the fields of msea_drake.scenes.arm.scenario.ArmScenario; units are in
# the key names.
name: arm_push
case: push
duration_s: 1.9
seed: 0
robot:                        # the arm: a model file plus these keys (docs/robots.md)
  model: package://msea_drake/panda.urdf   # our own Panda (capsules, published inertias)
  tcp_frame: panda_tcp        # 0.1034 m beyond the flange
  base_position_m: [0.0, 0.0, 0.0]   # the table top is at this height
  base_rpy_rad: [0.0, 0.0, 0.0]
  home_position_rad: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
  collision: convex_hull      # for meshes Drake refuses (the Panda has capsules only)
  mass_kg: 3.0                # representative m_u: only the Remark 5 check reads it
  max_force_N: 100.0          # unused: F_m,u comes from the torque limits per tick
  max_jerk_m_per_s3: 6500.0   # Franka's Cartesian jerk limit (Stage II profile)
  control_period_s: 0.001     # T_R = the plant step (Franka FCI: 1 kHz)
sensor:
  noise_sigma_m: 0.002
  dropout_probability: 0.0
  closest_pair_search: sensor_period   # all 28 pairs every T_s, the closest one per tick
estimator:                    # eq. (11)
  sample_period_s: 0.01       # T_s
  window_size: 5
  noise_sigma_floor_m: 0.002
  perception_range_m: 0.3     # d_P
  mode: line_fit
obstacle:                     # the bubble model (eq. 10) of the hand and the forearm
  bubble:
    nominal_bubble_m: 0.02
    speed_reference_m_per_s: 1.0
    sample_period_reference_s: 0.1
    frontal_impact_gain: 1.0
    default_meeting_angle_rad: 3.141592653589793
ic:                           # constant impedance along u (= the nominal task impedance)
  stiffness_N_per_m: 1000.0
  damping_N_s_per_m: 100.0
sea:
  stiffness_N_per_m: 1000.0
  energy_limit_J: 1.0
  power_limit_W: 2.0
msea:
  free_motion_stiffness_N_per_m: 6000.0  # k_M
  contact_stiffness_N_per_m: 1000.0      # k_0
  max_energy_J: 10.0                     # E_max
  safe_energy_J: 0.2                     # E_SAFE
  safe_power_W: 0.5                      # P_SAFE
  damping_saturation_N_s_per_m: 400.0    # b_sat (Remark 7)
  initial_tank_state: 2.0                # s(0): H(0) = 2 J
  min_tank_energy_J: 0.05
  min_braking_time_s: 0.05
  stiffness_blend_time_s: 0.2
  braking_plan_mode: exact
  stiffness_ramp_target: handover
  proximity_energy_range_m: 0.0          # Stage I keeps E_max at any distance (eq. 12 as printed)
  push_response: yield                   # Stage III yields to the push (docs/interpretation.md, "A person who pushes")
  push_memory_s: 0.2                     # a contact that flickers within 0.2 s goes on yielding
  contact_speed_limit_m_per_s: 0.2       # v_c, as arm.yaml (docs/interpretation.md)
  switching:
    distance_margin_m: 0.02
    force_margin_N: 0.5
    min_dwell_s: 0.05
scene:
  contact_model: hydroelastic_with_fallback
  discrete_contact_approximation: lagged
  human_path:                 # 0.45 m stroke in 1.8 s: 0.79 m/s peak, ~0.75 m/s at the touch
    hand_retracted_position_m: [0.5, 0.35, 0.29]
    hand_extended_position_m: [0.5, -0.04, 0.29]   # 8 cm past the touch: the push
    period_s: 1.5
    phase_rad: 0.0                    # retracted at t = 0, extended at 0.75 s, back at 1.5 s
  human_hold_stiffness_N_per_m: 5000.0   # 5x the IC impedance: the person, not the robot, sets the motion
  hunt_crossley_dissipation_s_per_m: 0.2
  friction_coefficient: 0.2
  robot_resolution_hint_m: 0.005   # rigid capsule meshes: 25 edges around the 2 cm finger
  human_resolution_hint_m: 0.01    # compliant capsule meshes (5 mm: same peaks, ~15 % slower)
  table_size_m: [1.2, 1.2, 0.04]
  table_center_xy_m: [0.3, 0.0]
reference:                    # the TCP holds still where the hand arrives
  center_m: [0.5, 0.0, 0.27]
  amplitude_m: [0.0, 0.0, 0.0]
  angular_frequency_rad_per_s: [0.0, 3.141592653589793, 6.283185307179586]
  phase_rad: [0.0, -1.5707963267948966, -1.5707963267948966]
  orientation_rpy_rad: [3.141592653589793, 0.0, 1.5707963267948966]
task:
  stiffness_N_per_m: 1000.0
  damping_N_s_per_m: 100.0
  rotational_stiffness_N_m_per_rad: 60.0
  rotational_damping_N_m_s_per_rad: 4.0
  posture_stiffness_N_m_per_rad: 5.0
  posture_damping_N_m_s_per_rad: 2.0
  orthogonal_law: sea
