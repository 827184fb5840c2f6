"""Exteroception from a depth camera (docs/perception.md): the point cloud view.

``cloud_visualizer`` (the person's points and the camera's frustum in
Meshcat). The camera itself sits lower in docs/layout.md's layers table:
``msea_drake.core.depth_camera`` (the ``sensor.camera`` section, pure
Python), ``msea_drake.core.depth_geometry`` (pure numpy: depth noise,
deprojection, point-to-capsule distances, look-at poses),
``msea_drake.core.depth_segmentation`` (the label clean-up) and
``msea_drake.systems.depth_range_sensor`` (the Drake LeafSystem and its
wiring). ``depth_range_sensor`` and ``geometry`` here re-export the latter
two for their last importers.
"""
