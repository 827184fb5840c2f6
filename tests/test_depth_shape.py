"""A part's shape from its visible points (msea_drake/core/depth_geometry.py):
the capsule fit, the remembered shape, the range to it and eq. (10)'s inputs.

The points are those a pinhole camera sees of a known capsule: each pixel's
ray is sphere-traced onto the capsule's signed distance, so the cluster has
the camera's pixel footprint, its silhouette and its hidden side.
"""

import dataclasses
import math

import numpy as np
import pytest

from msea_drake.core.bubble import ObstacleBubbleParams, obstacle_bubble_m
from msea_drake.core.depth_camera import DepthCameraConfig
from msea_drake.core.depth_geometry import (
    deproject,
    empty_shape_memory,
    fit_capsule,
    look_at_rotation,
    meeting_angle_rad,
    place_remembered_capsule,
    points_to_capsules,
    segments_closest,
    update_shape_memory,
)

#: The default hand: r = 3 cm, a 10 cm segment, along y, on the table.
RADIUS_M = 0.03
HALF_M = 0.05
CENTRE_M = np.array([0.5, 0.2, 0.29])
AXIS = np.array([0.0, 1.0, 0.0])


def _frame_of(axis):
    """R_WG with G's z along ``axis``."""
    z = np.asarray(axis, float) / np.linalg.norm(axis)
    x = np.cross([0.3, 0.5, 0.8], z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _seen_points(camera: DepthCameraConfig, centre=CENTRE_M, axis=AXIS, keep=None):
    """The capsule's points one pixel ray each (sphere tracing), world (M, 3)."""
    rotation = look_at_rotation(camera.position_m, camera.target_m)
    focal = 0.5 * camera.height_px / math.tan(0.5 * camera.fov_y_rad)
    rows, cols = np.mgrid[0 : camera.height_px, 0 : camera.width_px]
    rays_C = deproject(
        rows.ravel(),
        cols.ravel(),
        np.ones(rows.size),
        (focal, focal),
        ((camera.width_px - 1) / 2, (camera.height_px - 1) / 2),
    )
    rays_W = rays_C @ rotation.T
    rays_W /= np.linalg.norm(rays_W, axis=1)[:, None]
    origin = np.asarray(camera.position_m, float)
    # Only the rays that pass within the capsule's bounding sphere.
    to_centre = centre - origin
    miss = np.linalg.norm(to_centre - (rays_W @ to_centre)[:, None] * rays_W, axis=1)
    rays_W = rays_W[miss < HALF_M + RADIUS_M + 1e-3]
    travelled = np.zeros(len(rays_W))
    frame = _frame_of(axis)[None]
    for _ in range(200):
        distance, _, _ = points_to_capsules(
            origin + travelled[:, None] * rays_W, frame, centre[None], [HALF_M], [RADIUS_M]
        )
        travelled += np.minimum(distance[0], 0.05)
    points = origin + travelled[:, None] * rays_W
    hit = np.abs(points_to_capsules(points, frame, centre[None], [HALF_M], [RADIUS_M])[0][0])
    points = points[hit < 1e-6]
    return points if keep is None else points[keep(points)]


def _pixel_m(camera, points):
    axis = look_at_rotation(camera.position_m, camera.target_m)[:, 2]
    depth = float(np.mean((points - camera.position_m) @ axis))
    return 2 * depth * math.tan(0.5 * camera.fov_y_rad) / camera.height_px


OVERHEAD = DepthCameraConfig(position_m=(0.5, 0.2, 1.4), target_m=(0.5, 0.2, 0.29))
TRIPOD = DepthCameraConfig(position_m=(1.3, 0.9, 0.9), target_m=(0.5, 0.2, 0.29))


@pytest.mark.parametrize("camera", [OVERHEAD, TRIPOD], ids=["overhead", "tripod"])
def test_a_seen_capsule_gives_its_axis_radius_and_length(camera):
    points = _seen_points(camera)
    pixel = _pixel_m(camera, points)
    assert points.shape[0] > 100
    fit = fit_capsule(points, camera.position_m)
    memory = update_shape_memory(empty_shape_memory(), fit, pixel)
    # The axis within a degree; radius and length within a pixel's
    # footprint (4 mm at 1.1 m) of the truth; the hidden far side follows:
    # the fitted axis lies within a pixel of the true one.
    assert abs(float(memory[:3] @ AXIS)) > math.cos(math.radians(1.0))
    assert memory[3] == pytest.approx(RADIUS_M, abs=pixel)
    assert memory[4] == pytest.approx(2 * (HALF_M + RADIUS_M), abs=pixel)
    offset = fit.center_m - CENTRE_M
    assert np.linalg.norm(offset - (offset @ AXIS) * AXIS) < pixel
    assert fit.residual_m < 0.1 * RADIUS_M
    # Eq. (10)'s shape input: C_r = 1 / r within a pixel's share.
    assert 1.0 / memory[3] == pytest.approx(1.0 / RADIUS_M, rel=pixel / RADIUS_M)


def test_the_remembered_capsule_counts_the_end_the_robot_hides():
    camera = OVERHEAD
    whole = _seen_points(camera)
    pixel = _pixel_m(camera, whole)
    memory = update_shape_memory(empty_shape_memory(), fit_capsule(whole, camera.position_m), pixel)
    # A robot sphere (r = 2 cm) 1 cm beyond the capsule's -y end, and the
    # last 6 cm of that end hidden (the robot over it).
    tip = CENTRE_M - (HALF_M + RADIUS_M) * AXIS
    robot_centre = tip - 0.03 * AXIS
    rotations, origins = np.eye(3)[None], robot_centre[None]
    hidden = _seen_points(camera, keep=lambda p: p[:, 1] > tip[1] + 0.06)
    held = update_shape_memory(memory, fit_capsule(hidden, camera.position_m), pixel)
    np.testing.assert_array_equal(held, memory)  # a shorter view does not shrink it
    points_range = points_to_capsules(hidden, rotations, origins, [0.0], [0.02])[0].min()
    assert points_range > 0.06  # the visible points alone read the hidden 6 cm too
    placed = place_remembered_capsule(
        hidden, held, camera.position_m, rotations, origins, [0.0], [0.02]
    )
    gap, capsule, robot_G, robot_W, u, person_W, _ = placed
    # The true gap is 1 cm; the placement is within two pixels' footprints
    # (radius and length each within one) and never beyond the points' range.
    assert gap == pytest.approx(0.01, abs=2 * pixel)
    np.testing.assert_allclose(u, AXIS, atol=0.05)
    np.testing.assert_allclose(robot_W, robot_centre + 0.02 * u, atol=1e-12)
    np.testing.assert_allclose(robot_G, robot_W - robot_centre, atol=1e-12)
    assert capsule == 0 and person_W[1] == pytest.approx(tip[1], abs=2 * pixel)


def test_no_placement_without_a_memory_or_with_a_poor_fit():
    points = _seen_points(OVERHEAD)
    robot = (np.eye(3)[None], np.zeros((1, 3)), [0.0], [0.02])
    assert (
        place_remembered_capsule(points, empty_shape_memory(), OVERHEAD.position_m, *robot) is None
    )
    # A remembered radius a third of the seen one: the circle does not fit.
    wrong = np.array([*AXIS, RADIUS_M / 3, 0.16])
    assert place_remembered_capsule(points, wrong, OVERHEAD.position_m, *robot) is None
    # An axis that points at the camera cannot be placed from one view.
    assert fit_capsule(points, OVERHEAD.position_m, axis=(0.0, 0.0, 1.0)) is None


def test_segments_closest_matches_brute_force():
    generator = np.random.default_rng(3)
    for _ in range(10):
        centres = generator.normal(size=(2, 3))
        axes = generator.normal(size=(2, 3))
        axes /= np.linalg.norm(axes, axis=1)[:, None]
        halves = generator.uniform(0.0, 1.0, 2)
        on_a, on_b = segments_closest(
            centres[:1], axes[:1], halves[:1], centres[1], axes[1], halves[1]
        )
        s = np.linspace(-halves[0], halves[0], 401)
        t = np.linspace(-halves[1], halves[1], 401)
        a = centres[0] + s[:, None] * axes[0]
        b = centres[1] + t[:, None] * axes[1]
        brute = np.min(np.linalg.norm(a[:, None] - b[None], axis=2))
        spacing = max(halves) / 200
        assert np.linalg.norm(on_a - on_b) == pytest.approx(brute, abs=spacing)
        assert np.linalg.norm(on_a - on_b) <= brute + 1e-12


def test_meeting_angle_from_the_axis_and_u():
    assert meeting_angle_rad(AXIS, AXIS) == pytest.approx(math.pi)
    assert meeting_angle_rad(-AXIS, AXIS) == pytest.approx(math.pi)  # sign unknown: frontal
    assert meeting_angle_rad(AXIS, (1.0, 0.0, 0.0)) == pytest.approx(0.5 * math.pi)
    u = np.array([1.0, 1.0, 0.0]) / math.sqrt(2)
    assert meeting_angle_rad(AXIS, u) == pytest.approx(0.75 * math.pi)


def test_stage_fsm_takes_the_perceived_shape_for_its_bubble():
    from test_systems import METRIC, _advance, _fsm_context

    from msea_drake.core.fsm import StageSwitchingParams
    from msea_drake.systems.stage_fsm import DECISION_FIELDS, StageFsm

    bubble = ObstacleBubbleParams(nominal_bubble_m=0.02, frontal_impact_gain=2.0)
    params = dataclasses.replace(METRIC, bubble=bubble)
    system = StageFsm(params, StageSwitchingParams(), 1e-3, bubble_shape_input=True)
    index = DECISION_FIELDS.index("obstacle_bubble_m")
    sizes = []
    for shape in ([math.nan, math.nan], [1.0 / RADIUS_M, 0.5 * math.pi], [50.0, math.pi]):
        context = _fsm_context(system, 0.2, 0.5, 0.5)
        system.GetInputPort("bubble_shape").FixValue(context, shape)
        _advance(system, context, 0.0105)
        sizes.append(system.GetOutputPort("decision").Eval(context)[index])
    period_s = METRIC.estimator.sample_period_s
    expected = [
        obstacle_bubble_m(0.5, period_s, bubble),  # the scenario's: frontal, no curvature
        obstacle_bubble_m(
            0.5,
            period_s,
            dataclasses.replace(bubble, obstacle_curvature_per_m=1 / RADIUS_M),
            0.5 * math.pi,
        ),
        obstacle_bubble_m(
            0.5, period_s, dataclasses.replace(bubble, obstacle_curvature_per_m=50.0)
        ),
    ]
    np.testing.assert_allclose(sizes, expected, rtol=1e-12)
    # Shear (K_a out) with K_C = 1.33 is smaller than frontal without it (K_a = 2).
    assert sizes[1] < sizes[0] < sizes[2]
    assert "bubble_shape" not in [
        StageFsm(params, StageSwitchingParams(), 1e-3).get_input_port(i).get_name()
        for i in range(4)
    ]


def test_the_memory_averages_full_views_jumps_to_longer_and_holds_shorter():
    from msea_drake.core.depth_geometry import MEMORY_GAIN, CapsuleFit

    pixel = 0.004

    def fit(length, radius=RADIUS_M):
        return CapsuleFit(CENTRE_M, AXIS, 0.0, radius, -0.5 * length, 0.5 * length, 0.001)

    memory = update_shape_memory(empty_shape_memory(), fit(0.15), pixel)
    np.testing.assert_allclose(memory, [*AXIS, RADIUS_M + 0.5 * pixel, 0.15 + pixel])
    # Full views 1 pixel longer and shorter in turn: the average stays put
    # (a running maximum would keep the longer ones).
    for step in range(40):
        memory = update_shape_memory(memory, fit(0.15 + (-1) ** step * pixel), pixel)
    assert memory[4] == pytest.approx(0.15 + pixel, abs=MEMORY_GAIN * pixel)
    # A view longer by more than two pixels is a better one: taken at once.
    memory = update_shape_memory(memory, fit(0.17), pixel)
    assert memory[4] == pytest.approx(0.17 + pixel)
    # A partly hidden part (shorter by more than two pixels): held.
    held = update_shape_memory(memory, fit(0.12, radius=0.01), pixel)
    np.testing.assert_array_equal(held, memory)
    np.testing.assert_array_equal(update_shape_memory(memory, None, pixel), memory)
