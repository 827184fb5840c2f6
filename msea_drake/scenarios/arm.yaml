# The 7-DOF arm experiment (docs/arm.md explains every value). Keys are the
# fields of msea_drake.scenes.arm.scenario.ArmScenario; units are in the key names.
name: arm
duration_s: 6.0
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
  proximity_energy_range_m: 0.25         # Stage I's E_max falls to E_SAFE within 25 cm (Remark 5)
  keep_out_regions: [skull, face, neck]  # no contact permitted: stop at the bubble (docs/interpretation.md)
  keep_out_energy_J: 0.001               # E_SAFE's stand-in toward a keep-out part
  contact_speed_limit_m_per_s: 0.2       # v_c: Stages II-III brake an approach faster than this (docs/interpretation.md)
  switching:
    distance_margin_m: 0.03               # d_delta
    force_margin_N: 0.5
    min_dwell_s: 0.05
    repeat_hold_s: 0.5                   # a later return within one approach waits this long
scene:
  contact_model: hydroelastic_with_fallback
  discrete_contact_approximation: lagged
  human_path:
    hand_retracted_position_m: [0.5, 0.35, 0.29]
    hand_extended_position_m: [0.5, 0.05, 0.29]
    period_s: 6.0
    phase_rad: 0.5235987755982988     # pi/6: fully extended at t = 2.5 s
  human_hold_stiffness_N_per_m: 1000.0
  hunt_crossley_dissipation_s_per_m: 0.2
  friction_coefficient: 0.2
  robot_resolution_hint_m: 0.005   # rigid capsule meshes: 25 edges around the 2 cm finger
  human_resolution_hint_m: 0.01    # compliant capsule meshes (5 mm: same peaks, ~15 % slower)
  table_size_m: [1.2, 1.2, 0.04]
  table_center_xy_m: [0.3, 0.0]
reference:                    # y sweep +-0.2 m, period 2 s (0.63 m/s at y = 0)
  center_m: [0.5, 0.0, 0.3]
  amplitude_m: [0.0, 0.2, -0.03]
  angular_frequency_rad_per_s: [0.0, 3.141592653589793, 6.283185307179586]
  phase_rad: [0.0, -1.5707963267948966, -1.5707963267948966]
  orientation_rpy_rad: [3.141592653589793, 0.0, 1.5707963267948966]
task:
  # The six task gains (stiffness_N_per_m, damping_N_s_per_m, rotational_* and
  # posture_*) are not set here: each is its nominal value (1000 N/m, 100 N s/m,
  # 60 N m/rad, 4 N m s/rad, 5 N m/rad, 2 N m s/rad) capped for the arm's own
  # inertia at q(0), so a file that extends this one with another robot.model gets
  # gains its model can take. On this Panda no cap is active. `msea-drake describe`
  # prints them; docs/robots.md, "Gains from the model", gives the rules.
  orthogonal_law: sea
  neighbour_guard:              # MSEA only: a damper on the approach towards the other parts in reach (docs/interpretation.md)
    enabled: true
    range_m: 0.1                # parts whose sensed gap is below it
    touch_speed_m_per_s: 0.05   # v_touch: the approach speed allowed at contact
    approach_time_s: 0.1        # allowed speed = v_touch + gap / t_approach
    response_time_s: 0.005      # the excess is removed in about this time (>= the control period)
    limit_press: true           # cap the command's press on another touching part at sqrt(2 k_0 E_SAFE)
    touch_gap_m: 0.002          # a part whose sensed gap is at most this touches (for the press limit)
ssm:                          # ISO/TS 15066 speed and separation monitoring (docs/arm.md, "SSM on the arm")
  reaction_time_s: 0.1        # T_r: sensor period, estimator window, controller and stop latency
  deceleration_m_per_s2: 10.0 # a, the braking S_p assumes and the protective stop applies (< a_m = F_m,u / m_u)
  intrusion_distance_m: 0.0   # C: the range is measured to the body itself
  sensor_uncertainty_m: 0.006 # Z_d: 3 sigma of the 2 mm range noise
  robot_uncertainty_m: 0.0    # Z_r: the closest point's position is exact in simulation
  max_speed_m_per_s: 10.0     # caps the logged v_allowed only (no governor on the arm)
  control_period_s: 0.001     # = T_R
  stiffness_N_per_m: 1000.0   # k_0 along u: IC's, so SSM is IC where S_p does not bind
  damping_N_s_per_m: 100.0    # b_0 along u: IC's
  max_rate_increase_per_s: 2.0       # r_dot: the path rate returns from 0 to 1 in 0.5 s once the person leaves
  human_speed_margin_m_per_s: 0.19   # Z_v: 3 sigma of the line-fit closing speed (2 mm, n = 5, T_s = 10 ms)
pfl:                          # power and force limiting speed cap (impedance: ic's); docs/arm.md, "PFL on the arm"
  force_limit_fraction: 1.0   # f: v_max = f F_T / sqrt(mu k), 1 = the region's ISO transient limit itself
  relative_speed: false       # the robot's own approach speed is capped (true: minus the estimated human speed)
