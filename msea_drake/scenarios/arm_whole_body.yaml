# A whole-body person standing at the table's edge, the right arm reaching
# into the robot's sweep (docs/people.md explains every value). Only what
# differs from arm.yaml; keys are the fields of the arm scenario
# (scene.human_parts: msea_drake.humans.parts.HumanPart).
#
# Sources and choices:
# - Segment lengths: de Leva, "Adjustments to Zatsiorsky-Seluyanov's segment
#   inertia parameters", J. Biomechanics 29(9):1223-1230, 1996, Table 4, men
#   (stature 1.741 m, 73.0 kg): head (vertex-C7) 242.9 mm, upper trunk
#   (C7-xiphoid) 242.1 mm, middle trunk (xiphoid-omphalion) 215.5 mm, lower
#   trunk (omphalion-hip joint centres) 145.7 mm, upper arm 281.7 mm,
#   forearm 268.9 mm, hand (wrist-3rd metacarpale) 86.2 mm. Standing erect,
#   the landmarks lie at stature minus the summed lengths above them.
# - Breadths and depths (capsule radii, chest 0.24 m deep and 0.36 m wide,
#   hips 0.36 m wide, head 0.2 m): rounded adult-male values of our own choice,
#   not taken from a standard (docs/people.md).
# - Masses: every part has its ISO/TS 15066 region's effective mass m_H
#   (Table A.3, msea_drake/core/iso15066.py), the two-mass transient model's,
#   not de Leva's segment masses (docs/people.md lists both).
# - Placement (our choice): a standing workbench 0.95 m high (table top
#   z = 0, floor z = -0.95), the person's front 3 cm behind the table's edge
#   (x = 0.75 m with the table below), facing the robot (-x); the head leans
#   6 cm forward, as when looking at the work.
name: arm_whole_body
extends: arm.yaml
scene:
  table_size_m: [0.9, 1.2, 0.04]      # x in [-0.15, 0.75] m: the person stands at x >= 0.78 m
  table_center_xy_m: [0.3, 0.0]
  sensor_broadphase_distance_m: 0.45  # SceneGraph's broadphase: pairs within 0.45 m (d_P 0.3 m)
  human_path:                         # the right hand: from beside the chest into the sweep
    hand_retracted_position_m: [0.74, 0.22, 0.29]
    hand_extended_position_m: [0.5, 0.05, 0.29]
    period_s: 6.0
    phase_rad: 0.5235987755982988     # pi/6: fully extended at t = 2.5 s
  human_parts:
    # The reaching right arm: the hand follows the path, the forearm and the
    # upper arm move 0.75 and 0.25 of it (a stretching arm; positions are
    # relative to the hand when fully extended, capsules along the reach).
    - {name: right_hand, region: hand, shape: capsule, radius_m: 0.03, length_m: 0.10,
       motion: path, position_m: [0.0, 0.0, 0.0], path_gain: 1.0}
    - {name: right_forearm, region: forearm, shape: capsule, radius_m: 0.04, length_m: 0.22,
       motion: path, position_m: [0.1632049, 0.1156035, 0.0], path_gain: 0.75}
    - {name: right_upper_arm, region: upper_arm, shape: capsule, radius_m: 0.045,
       length_m: 0.16, axis: [0.4763, -0.0929, 0.8744], motion: path,
       position_m: [0.3428, 0.1912, 0.105], path_gain: 0.25}
    # The trunk and the head, held where they stand.
    - {name: head, region: skull, shape: sphere, radius_m: 0.10, motion: fixed,
       position_m: [0.84, 0.0, 0.68]}
    - {name: neck, region: neck, shape: capsule, radius_m: 0.055, length_m: 0.05,
       axis: [-0.3, 0.0, 1.0], motion: fixed, position_m: [0.88, 0.0, 0.54]}
    - {name: chest, region: chest, shape: capsule, radius_m: 0.12, length_m: 0.12,
       axis: [0.0, 1.0, 0.0], motion: fixed, position_m: [0.90, 0.0, 0.42]}
    - {name: abdomen, region: abdomen, shape: capsule, radius_m: 0.11, length_m: 0.10,
       axis: [0.0, 1.0, 0.0], motion: fixed, position_m: [0.89, 0.0, 0.19]}
    - {name: pelvis, region: pelvis, shape: capsule, radius_m: 0.11, length_m: 0.14,
       axis: [0.0, 1.0, 0.0], motion: fixed, position_m: [0.89, 0.0, -0.02]}
    # The left arm hangs beside the trunk, beyond the table's edge.
    - {name: left_upper_arm, region: upper_arm, shape: capsule, radius_m: 0.045,
       length_m: 0.19, motion: fixed, position_m: [0.90, -0.23, 0.37]}
    - {name: left_forearm, region: forearm, shape: capsule, radius_m: 0.04, length_m: 0.19,
       motion: fixed, position_m: [0.90, -0.23, 0.09]}
    - {name: left_hand, region: hand, shape: capsule, radius_m: 0.03, length_m: 0.10,
       motion: fixed, position_m: [0.90, -0.23, -0.12]}
reference:   # arm.yaml's sweep; the x frequency lets a campaign's lunge (amplitude_m[0] > 0) reach the person
  angular_frequency_rad_per_s: [3.141592653589793, 3.141592653589793, 6.283185307179586]
  phase_rad: [-1.5707963267948966, -1.5707963267948966, -1.5707963267948966]
