# The clamping case (ISO/TS 15066 quasi-static contact): a hand lying flat on
# the table under the TCP, the TCP moving straight down onto the table top
# where the hand lies, so the robot presses the hand into the table, which
# holds it: it cannot recoil. Only what differs from arm.yaml; docs/arm.md
# ("Clamping") explains the values and the measured figures.
name: arm_clamp
extends: arm.yaml
case: clamp
duration_s: 2.5               # the descent ends at 0.9 s; then 1.6 s of pressing
scene:
  human_table_contact: true   # the person's parts touch the table (they lie on it)
  human_parts:                # arm.yaml's hand and forearm, lying along x on the table top (z = 0)
    - {name: hand, region: hand, shape: capsule, radius_m: 0.03, length_m: 0.10,
       axis: [1.0, 0.0, 0.0], motion: fixed, position_m: [0.5, 0.0, 0.03],
       rests_on_table: true}
    - {name: forearm, region: forearm, shape: capsule, radius_m: 0.04, length_m: 0.22,
       axis: [1.0, 0.0, 0.0], motion: fixed, position_m: [0.7, 0.0, 0.04],
       rests_on_table: true}
reference:                    # straight down over the hand to the table top, then held there:
  center_m: [0.5, 0.0, 0.15]  # z = 0.15 + 0.15 cos(3.5 t) until t = pi / 3.5 = 0.898 s (z = 0)
  amplitude_m: [0.0, 0.0, 0.15]
  angular_frequency_rad_per_s: [0.0, 0.0, 3.5]   # 0.525 m/s at most, 0.42 m/s at the hand's top
  phase_rad: [0.0, 0.0, 1.5707963267948966]
  hold_after_s: 0.8975979010256552
