# A hand that hovers beside the sweep (issue 19's hard cases, docs/arm.md "A hand
# that hovers"): the hand sways 2 cm along x, 3-17 cm from the passing fingers,
# within the perception range d_P for the whole run, and is never touched by IC.
# Without the repeat hold (msea.switching.repeat_hold_s) MSEA sat in Stage II,
# at k_0, for as long as the hand stayed.
extends: arm.yaml
name: arm_hover
case: hover
scene:
  human_path:                 # the hand reaches along -x, its forearm behind it
    hand_retracted_position_m: [0.665, 0.0, 0.28]
    hand_extended_position_m: [0.645, 0.0, 0.28]
    period_s: 3.0
    phase_rad: 0.0
