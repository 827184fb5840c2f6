"""Where a depth camera goes when the scenario does not say: from the scene's geometry.

A camera that looks down on the robot sees its top and hides what lies
under it, which is where the robot meets a hand that reaches below it. A
camera that looks along the line from the robot to the person sees the
robot in front of the person and hides the gap between them. So the default
camera (``sensor.camera.position_m: null``) looks across that line, from
the side, at ``ELEVATION_DEG`` above the horizontal (the table is below):

    a      = horizontal unit vector from the robot's sweep towards the
             person's hand path (the approach)
    s      = z x a, the side, pointing away from the robot's base
    view   = cos(e) s + sin(e) z
    target = the centre of the workspace's bounding box
    p_C    = target + D view

with D the least distance (m) at which every workspace point lies inside
the image with ``MARGIN`` of its half-angles to spare, and no nearer than
``min_depth_m`` + ``MIN_CLEARANCE_M``. Pure numpy: the arm scene gives the
workspace (``msea_drake.scenes.arm.scenario``), ``scenes.arm.checks`` then
checks the result like any camera.
"""

import math

import numpy as np

__all__ = ["ELEVATION_DEG", "MARGIN", "MIN_CLEARANCE_M", "place_camera"]

#: The view's elevation above the horizontal (deg).
ELEVATION_DEG = 45.0
#: Share of the image's half-angles the workspace may fill.
MARGIN = 0.8
#: The nearest workspace point stays this much beyond min_depth_m (m).
MIN_CLEARANCE_M = 0.2


def _unit(vector) -> np.ndarray:
    vector = np.asarray(vector, dtype=float)
    return vector / np.linalg.norm(vector)


def place_camera(
    sweep_points_m,
    person_points_m,
    robot_base_m,
    *,
    fov_y_rad: float,
    aspect: float,
    min_depth_m: float,
    target_m=None,
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The default camera's (position, target) (m, world) for a workspace.

    Args:
        sweep_points_m: (K, 3) points of the robot's task (its reference
            sweep), world.
        person_points_m: (L, 3) points of the person's path (the hand's),
            world.
        robot_base_m: the robot's base (m), world.
        fov_y_rad: the vertical field of view (rad).
        aspect: the image's width / height.
        min_depth_m: the nearest depth the camera measures (m).
        target_m: the point to look at (m, world); None: the centre of the
            workspace's bounding box.

    Returns:
        (position_m, target_m), as ``DepthCameraConfig`` takes them.

    Raises:
        ValueError: for empty or non-finite points.
    """
    sweep = np.asarray(sweep_points_m, dtype=float).reshape(-1, 3)
    person = np.asarray(person_points_m, dtype=float).reshape(-1, 3)
    points = np.vstack([sweep, person])
    if sweep.shape[0] == 0 or person.shape[0] == 0 or not np.isfinite(points).all():
        raise ValueError(
            "sweep_points_m and person_points_m must be non-empty and finite to place the camera"
        )
    target = (
        0.5 * (points.min(axis=0) + points.max(axis=0))
        if target_m is None
        else np.asarray(target_m, dtype=float)
    )
    approach = person.mean(axis=0) - sweep.mean(axis=0)
    approach[2] = 0.0
    if np.linalg.norm(approach) < 1e-6:
        approach = np.array([1.0, 0.0, 0.0])
    approach = _unit(approach)
    up_world = np.array([0.0, 0.0, 1.0])
    side = np.cross(up_world, approach)
    # Away from the robot's base: its links then stand behind the workspace.
    base_offset = np.subtract(target, robot_base_m)
    if float(side @ base_offset) < 0.0:
        side = -side
    elevation = math.radians(ELEVATION_DEG)
    view = _unit(math.cos(elevation) * side + math.sin(elevation) * up_world)
    forward = -view
    right = _unit(np.cross(forward, up_world))
    up = np.cross(right, forward)
    tan_y = MARGIN * math.tan(0.5 * fov_y_rad)
    tan_x = MARGIN * math.tan(0.5 * fov_y_rad) * aspect
    relative = points - target
    depth_offset = relative @ forward  # + : beyond the target
    distance = max(
        float(np.max(np.abs(relative @ right) / tan_x - depth_offset)),
        float(np.max(np.abs(relative @ up) / tan_y - depth_offset)),
        float(np.max(min_depth_m + MIN_CLEARANCE_M - depth_offset)),
    )
    position = target + distance * view
    return tuple(float(v) for v in position), tuple(float(v) for v in target)
