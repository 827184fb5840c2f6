# Section V of the paper, with the defaults of docs/interpretation.md and
# docs/parameters.md for what the paper leaves unstated. Keys are the fields of
# msea_drake.scenes.slider.scenario.Scenario and of the core parameter classes; units are in
# the key names.
name: paper
duration_s: 12.566370614359172   # 4 pi: two contacts
seed: 0
robot:
  mass_kg: 1.0                # m_R
  max_force_N: 100.0          # F_m (a_m = 100 m/s^2, eq. 8)
  max_jerk_m_per_s3: 1000.0   # j_m
  control_period_s: 0.001     # T_R
robot_initial_position_m: 0.0 # x_R(0)
reference:                    # x_V(t) = 2 sin t
  offset_m: 0.0
  amplitude_m: 2.0
  angular_frequency_rad_per_s: 1.0
  phase_rad: 0.0
obstacle:
  path:                       # x_O(t) = 2.5 - sin t
    offset_m: 2.5
    amplitude_m: -1.0
    angular_frequency_rad_per_s: 1.0
    phase_rad: 0.0
  mass_kg: 5.0                # driven by a stiff PD
  bubble:                     # eq. (10)
    nominal_bubble_m: 0.05            # dbar_O
    speed_reference_m_per_s: 1.0      # K_v = 1 + v / (1 m/s)
    sample_period_reference_s: 0.1    # K_t = 1 + T_s / (0.1 s)
    frontal_impact_gain: 1.0          # K_a
    default_meeting_angle_rad: 3.141592653589793   # frontal
contact:
  stiffness_N_per_m: 100.0    # k_m, eq. (3)
  dissipation_s_per_m: 0.001  # Hunt-Crossley, just enough for the solver (-0.2 % on the peak)
  plant_time_step_s: 0.001
sensor:
  noise_sigma_m: 0.005
  dropout_probability: 0.0
estimator:                    # eq. (11)
  sample_period_s: 0.02       # T_s
  window_size: 5              # l = 4
  noise_sigma_floor_m: 0.005  # the sensor's rated noise
  perception_range_m: 1.5     # d_P
  mode: line_fit
ic:
  stiffness_N_per_m: 100.0    # k_0
  damping_N_s_per_m: 20.0     # b_0
sea:
  stiffness_N_per_m: 100.0
  energy_limit_J: 3.0
  power_limit_W: 5.0
msea:
  free_motion_stiffness_N_per_m: 400.0   # k_M
  contact_stiffness_N_per_m: 100.0       # k_0
  max_energy_J: 10.0                     # E_max
  safe_energy_J: 1.0                     # E_SAFE
  safe_power_W: 0.5                      # P_SAFE
  damping_saturation_N_s_per_m: 200.0    # b_sat (Remark 7)
  initial_tank_state: 5.0                # s(0): H(0) = 12.5 J
  min_tank_energy_J: 0.1                 # eps
  min_braking_time_s: 0.05
  stiffness_blend_time_s: 0.2
  braking_plan_mode: exact
  stiffness_ramp_target: handover_closing
  switching:                             # Remark 8
    distance_margin_m: 0.1               # d_delta
    force_margin_N: 0.5                  # F_delta
    min_dwell_s: 0.05
    repeat_hold_s: 0.5                   # a later return within one approach waits this long
ssm:                          # ISO/TS 15066 speed and separation monitoring baseline
  reaction_time_s: 0.1        # T_r: sensor period, controller and stop latency
  deceleration_m_per_s2: 10.0 # a, the guaranteed braking deceleration
  intrusion_distance_m: 0.0   # C (the range is measured to the body itself)
  sensor_uncertainty_m: 0.015 # Z_d (3 sigma of the 5 mm range noise)
  robot_uncertainty_m: 0.0    # Z_r
  max_speed_m_per_s: 10.0     # governor speed limit (none in Section V)
  control_period_s: 0.001     # = T_R
  stiffness_N_per_m: 100.0    # k_0 under the governor (IC's)
  damping_N_s_per_m: 20.0     # b_0
body_region:                  # with obstacle.body_region set (ISO/TS 15066 presets)
  contact_stiffness: false    # true: k_m = the region's k
  safe_energy: false          # true: E_SAFE = F_T^2 / (2 k)
