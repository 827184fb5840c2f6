"""Exteroception from a depth camera (docs/perception.md).

``config`` (the ``sensor.camera`` section, pure Python), ``geometry`` (pure
numpy: depth noise, deprojection, point-to-capsule distances, look-at poses)
and ``depth_range_sensor`` (the Drake LeafSystem and its wiring).
"""
