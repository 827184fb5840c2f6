"""Moved: the depth camera's range sensor is ``msea_drake.systems.depth_range_sensor``.

A LeafSystem and its builder function belong to the Drake systems row of
docs/layout.md's layers table. This module re-exports them (an import down
the table) until ``msea_drake.diagrams.msea_stack`` imports the new path;
then it goes.
"""

from msea_drake.systems.depth_range_sensor import (
    DepthFrame,
    DepthRangeSensor,
    add_depth_camera,
    add_depth_range_sensor,
)

__all__ = ["DepthFrame", "DepthRangeSensor", "add_depth_camera", "add_depth_range_sensor"]
