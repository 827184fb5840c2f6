# The depth-camera arm scenario with the camera on a tripod beside the cell,
# 0.9 m high, looking at the hand's path from the person's right
# (docs/perception.md). Only what differs from arm_depth_camera.yaml.
name: arm_depth_camera_tripod
extends: arm_depth_camera.yaml
sensor:
  camera:
    position_m: [1.3, 0.9, 0.9]
    target_m: [0.5, 0.2, 0.29]
