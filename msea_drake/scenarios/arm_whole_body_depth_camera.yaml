# The whole-body scenario with a depth camera as the range sensor
# (docs/perception.md): the camera of arm_depth_camera.yaml mounted 1.1 m
# over the table on the robot's side, facing the person's front across the
# robot's sweep, so that all 11 parts are in view at the start (from the
# person's right side the trunk hides the left hand; the robot can hide the
# reaching hand, as at t = 1 s). Only what differs from arm_whole_body.yaml.
name: arm_whole_body_depth_camera
extends: arm_whole_body.yaml
estimator:
  sample_period_s: 0.033      # T_s = the camera's frame period (30.3 Hz, on the 1 ms plant grid)
sensor:
  kind: depth_camera
  camera:
    width_px: 320
    height_px: 240
    fov_y_rad: 0.9
    position_m: [0.2, 0.45, 1.1]    # over the table, on the robot's side
    target_m: [0.8, 0.0, 0.3]       # the person's front, at the table's height
    min_depth_m: 0.1
    max_depth_m: 4.0
    noise_sigma_m: 0.0012           # sigma_z = a + b (z - z0)^2: Nguyen et al. 2012 (Kinect)
    noise_quadratic_per_m: 0.0019
    noise_reference_depth_m: 0.4
    dropout_probability: 0.0
    latency_s: 0.0
    mislabel_probability: 0.0
    self_filter_margin_m: null
    min_points: 5
    max_points_per_part: 4000
    range_model: capsule            # also to each part's fitted, remembered capsule (the hidden side counts)
    fit_min_points: 30
    bubble_shape: perceived         # eq. (10)'s C_r = 1/r and phi from each part's fitted shape
