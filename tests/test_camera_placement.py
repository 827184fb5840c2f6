"""The default depth camera's pose, from the scene's geometry (msea_drake.core.camera_placement).

- Every workspace point lies inside the image, within the margin, and
  beyond the nearest measurable depth.
- The camera looks across the line from the sweep to the person (not along
  it: the gap between them stays in view), from the side away from the
  robot's base, at the stated elevation.
- On arm.yaml with ``sensor.kind: depth_camera`` the pose follows the scene:
  move the hand's path and the camera moves with it; the pre-run camera
  check passes; a file's own pose is kept as given.
- Bad input is refused by name.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from msea_drake.core.camera_placement import ELEVATION_DEG, MARGIN, place_camera
from msea_drake.core.depth_geometry import look_at_rotation
from msea_drake.scenes.arm.checks import check_camera_view
from msea_drake.scenes.arm.scenario import load_arm_scenario

FOV_Y_RAD = 0.9
ASPECT = 320 / 240
MIN_DEPTH_M = 0.1

_coordinate = st.floats(min_value=-1.0, max_value=1.0)
_point = st.tuples(_coordinate, _coordinate, st.floats(min_value=0.0, max_value=0.8))


def _in_image(position, target, points):
    """Per point: (x/z, y/z) in units of the image's half-extent, and z (m)."""
    rotation = look_at_rotation(position, target)
    camera = (np.asarray(points) - position) @ rotation
    half_y = math.tan(0.5 * FOV_Y_RAD)
    return (
        camera[:, 0] / camera[:, 2] / (half_y * ASPECT),
        camera[:, 1] / camera[:, 2] / half_y,
        camera[:, 2],
    )


@settings(max_examples=60, deadline=None)
@given(st.lists(_point, min_size=1, max_size=8), st.lists(_point, min_size=1, max_size=4))
def test_every_workspace_point_is_in_the_image_within_the_margin(sweep, person):
    base = (0.0, 0.0, 0.0)
    position, target = place_camera(
        sweep, person, base, fov_y_rad=FOV_Y_RAD, aspect=ASPECT, min_depth_m=MIN_DEPTH_M
    )
    x, y, z = _in_image(position, target, list(sweep) + list(person))
    assert np.all(z >= MIN_DEPTH_M + 0.2 - 1e-9)
    assert np.all(np.abs(x) <= MARGIN + 1e-9) and np.all(np.abs(y) <= MARGIN + 1e-9)


def test_the_camera_looks_across_the_approach_from_the_side_away_from_the_base():
    sweep = [(0.5, -0.2, 0.3), (0.5, 0.2, 0.3)]
    person = [(0.5, 0.6, 0.3), (0.5, 0.3, 0.3)]  # the hand comes along -y
    position, target = place_camera(
        sweep, person, (0.0, 0.0, 0.0), fov_y_rad=FOV_Y_RAD, aspect=ASPECT, min_depth_m=0.1
    )
    view = np.subtract(position, target)
    view /= np.linalg.norm(view)
    assert view[1] == pytest.approx(0.0, abs=1e-12)  # across y, the approach
    assert view[0] > 0.0  # on the far side of the sweep from the base at x = 0
    assert math.degrees(math.asin(view[2])) == pytest.approx(ELEVATION_DEG)
    with pytest.raises(ValueError, match="sweep_points_m"):
        place_camera([], person, (0, 0, 0), fov_y_rad=0.9, aspect=1.0, min_depth_m=0.1)


def test_the_arms_default_camera_follows_the_scene():
    scenario = load_arm_scenario().with_values({"sensor.kind": "depth_camera"})
    assert not scenario.sensor.camera.is_placed
    camera = scenario.sensor_config().camera
    assert camera.is_placed
    check_camera_view(scenario)  # it sees every waypoint and the hand's path
    moved = scenario.with_values(
        {
            "scene.human_path.hand_retracted_position_m": (0.7, 0.35, 0.29),
            "scene.human_path.hand_extended_position_m": (0.7, 0.05, 0.29),
        }
    )
    assert moved.sensor_config().camera.target_m != camera.target_m
    check_camera_view(moved)
    # The stack gets the placed camera.
    assert scenario.stack_config().sensor.camera == camera
    # A file's own pose is kept.
    given_pose = scenario.with_values(
        {"sensor.camera.position_m": (0.5, 0.2, 1.5), "sensor.camera.target_m": (0.5, 0.2, 0.3)}
    )
    assert given_pose.sensor_config().camera.position_m == (0.5, 0.2, 1.5)


def test_a_position_alone_is_aimed_at_the_workspace():
    scenario = load_arm_scenario().with_values(
        {"sensor.kind": "depth_camera", "sensor.camera.position_m": (0.5, 0.2, 1.5)}
    )
    camera = scenario.sensor_config().camera
    placed = load_arm_scenario().with_values({"sensor.kind": "depth_camera"})
    assert camera.position_m == (0.5, 0.2, 1.5)
    assert camera.target_m == placed.sensor_config().camera.target_m
    check_camera_view(scenario)
