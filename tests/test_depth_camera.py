"""The depth camera as the range sensor (msea_drake/perception, docs/perception.md).

Rendering needs EGL (Debian's libegl1 and libegl-mesa0, installed by
.ci/install_egl.sh): without it the rendering tests skip with the reason,
and under CI=true they fail (.ci/run installs it). Images are small and runs
short (the whole file ~30 s on two cores).
"""

import ctypes
import math
import os

import numpy as np
import pytest
from pydrake.geometry import Box, Capsule, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.framework import DiagramBuilder

from msea_drake.core.depth_camera import DepthCameraConfig
from msea_drake.core.depth_geometry import (
    closest_to_capsules,
    deproject,
    look_at_rotation,
    points_to_capsules,
)
from msea_drake.stack_config import SensorConfig


def require_egl() -> None:
    """Skips without libEGL (fails under CI=true, where .ci/run installs it)."""
    try:
        ctypes.CDLL("libEGL.so.1")
    except OSError as error:
        message = f"headless rendering needs libEGL (apt-get install libegl1 libegl-mesa0): {error}"
        if os.environ.get("CI") == "true":
            pytest.fail(message + " (CI=true: .ci/install_egl.sh should have installed it)")
        pytest.skip(message)


# --- pure numpy -------------------------------------------------------------


def test_point_to_capsule_distance_matches_the_analytic_one():
    rotation = np.eye(3)[None]
    origin = np.zeros((1, 3))
    points = np.array([[0.3, 0.0, 0.0], [0.0, 0.0, 0.5], [0.0, 0.2, -0.05], [0.01, 0.0, 0.0]])
    distance, surface_G, direction = points_to_capsules(points, rotation, origin, [0.1], [0.05])
    # Side, beyond the cap, side within the cylinder, inside (negative).
    np.testing.assert_allclose(distance[0], [0.25, 0.35, 0.15, -0.04], atol=1e-12)
    np.testing.assert_allclose(surface_G[0, 1], [0.0, 0.0, 0.15], atol=1e-12)
    np.testing.assert_allclose(direction[0, 2], [0.0, 1.0, 0.0], atol=1e-12)
    gap, capsule, point, _, surface_W, u = closest_to_capsules(
        points, rotation, origin, [0.1], [0.05]
    )
    assert (capsule, point) == (0, 3) and gap == pytest.approx(-0.04)
    np.testing.assert_allclose(surface_W, [0.05, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(u, [1.0, 0.0, 0.0], atol=1e-12)  # outward, also inside


def test_look_at_and_deprojection_put_the_target_on_the_optical_axis():
    for position, target in (
        ((1.0, 0.5, 1.0), (0.0, 0.0, 0.2)),
        ((0.5, 0.2, 1.4), (0.5, 0.2, 0.3)),
    ):
        rotation = look_at_rotation(position, target)
        np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
        assert np.linalg.det(rotation) == pytest.approx(1.0)
        axis = np.subtract(target, position) / np.linalg.norm(np.subtract(target, position))
        np.testing.assert_allclose(rotation[:, 2], axis, atol=1e-12)
    point = deproject([59.5], [79.5], [2.0], (100.0, 100.0), (79.5, 59.5))
    np.testing.assert_allclose(point, [[0.0, 0.0, 2.0]])


def test_camera_keys_are_validated_with_their_names():
    with pytest.raises(ValueError, match=r"sensor\.camera\.fov_y_rad"):
        DepthCameraConfig(fov_y_rad=4.0)
    with pytest.raises(ValueError, match=r"sensor\.camera\.target_m"):
        DepthCameraConfig(position_m=(0, 0, 1), target_m=(0, 0, 1.001))
    with pytest.raises(ValueError, match=r"sensor\.camera\.latency_s"):
        DepthCameraConfig(latency_s=-0.1)
    with pytest.raises(ValueError, match=r"sensor\.kind"):
        SensorConfig(kind="lidar")
    assert SensorConfig().kind == "geometry"
    # Nguyen et al. 2012: 1.2 mm + 1.9 mm/m^2 (z - 0.4 m)^2.
    assert DepthCameraConfig().depth_sigma_m(1.4) == pytest.approx(0.0031)


def test_the_shipped_camera_scenarios_load():
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    for name in ("arm_depth_camera", "arm_depth_camera_tripod"):
        scenario = load_arm_scenario(name)
        assert scenario.sensor.kind == "depth_camera"
        assert scenario.estimator.sample_period_s == pytest.approx(0.033)
        assert scenario.sensor.camera.range_model == "capsule"
        assert scenario.sensor.camera.bubble_shape == "perceived"
    assert load_arm_scenario("arm").sensor.kind == "geometry"


# --- rendered scenes ----------------------------------------------------------


def _known_scene(camera: DepthCameraConfig):
    """A vertical robot capsule beside a person sphere and a person box, welded.

    Robot capsule r = 0.04, length 0.4, at the origin; the sphere (R = 0.06)
    centred at (0.2, 0, 0): gap 0.1 m; the box (0.1 m cube) centred at
    (0, 0.19, 0): gap 0.1 m. Returns (diagram, sensor, true gaps).
    """
    from msea_drake.systems.depth_range_sensor import (
        DepthRangeSensor,
        add_depth_camera,
        camera_pose,
        capsule_parameters,
    )

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    inertia = SpatialInertia.SolidSphereWithMass(1.0, 0.1)
    bodies = []
    for name, shape, position in (
        ("robot", Capsule(0.04, 0.4), (0.0, 0.0, 0.0)),
        ("sphere", Sphere(0.06), (0.2, 0.0, 0.0)),
        ("box", Box(0.1, 0.1, 0.1), (0.0, 0.19, 0.0)),
    ):
        body = plant.AddRigidBody(name, inertia)
        plant.WeldFrames(plant.world_frame(), body.body_frame(), RigidTransform(position))
        plant.RegisterVisualGeometry(body, RigidTransform(), shape, name, [0.8, 0.6, 0.5, 1.0])
        plant.RegisterCollisionGeometry(body, RigidTransform(), shape, name, _friction())
        bodies.append(body)
    plant.Finalize()
    robot_ids = tuple(plant.GetCollisionGeometriesForBody(bodies[0]))
    rgbd = add_depth_camera(builder, scene_graph, camera)
    half, radii = capsule_parameters(scene_graph.model_inspector(), robot_ids)
    labels = ((int(bodies[1].index()),), (int(bodies[2].index()),))
    sensor = builder.AddSystem(
        DepthRangeSensor(camera, camera_pose(camera), robot_ids, half, radii, labels, 0.05)
    )
    builder.Connect(scene_graph.get_query_output_port(), sensor.GetInputPort("geometry_query"))
    builder.Connect(rgbd.depth_image_32F_output_port(), sensor.GetInputPort("depth_image"))
    builder.Connect(rgbd.label_image_output_port(), sensor.GetInputPort("label_image"))
    from pydrake.systems.primitives import ConstantVectorSource

    seed = builder.AddSystem(ConstantVectorSource([0.25]))
    builder.Connect(seed.get_output_port(), sensor.GetInputPort("seed_uniform"))
    return builder.Build(), sensor, np.array([0.1, 0.1])


def _friction():
    from pydrake.multibody.plant import CoulombFriction

    return CoulombFriction(0.5, 0.5)


def _measure(camera):
    from pydrake.systems.analysis import Simulator

    diagram, sensor, truth = _known_scene(camera)
    simulator = Simulator(diagram)
    simulator.Initialize()
    context = sensor.GetMyContextFromRoot(simulator.get_context())
    ranges = sensor.GetOutputPort("range_m").Eval(context)
    valid = sensor.GetOutputPort("valid").Eval(context)
    pairs = sensor.GetOutputPort("closest_pairs").Eval(context).reshape(2, -1)
    return ranges, valid, pairs, truth


#: Looking down from 0.8 m above: the sphere's equator and the box's top edge
#: facing the robot are in view. The range to the visible points (not the
#: default remembered capsule, which reads a box's range short by design):
#: these tests measure the points' geometry.
OVERHEAD = dict(
    width_px=160,
    height_px=120,
    position_m=(0.1, 0.1, 0.8),
    target_m=(0.1, 0.1, 0.0),
    range_model="points",
)
#: One pixel's footprint at 0.8 m (m): 2 z tan(fov_y / 2) / height = 6.4 mm,
#: the resolution limit of a range (the nearest pixel's ray hits the surface
#: up to a pixel inside the silhouette; VTK's tessellated sphere adds ~0.5 mm).
PIXEL_M = 2 * 0.8 * math.tan(0.5 * DepthCameraConfig().fov_y_rad) / 120


def test_known_sphere_and_box_give_the_right_range():
    require_egl()
    exact = DepthCameraConfig(**OVERHEAD, noise_sigma_m=0.0, noise_quadratic_per_m=0.0)
    ranges, valid, pairs, truth = _measure(exact)
    np.testing.assert_array_equal(valid, [1.0, 1.0])
    # Without noise: within a pixel's footprint and never below the truth.
    assert np.all(ranges >= truth - 1e-3) and np.all(ranges <= truth + 1.2 * PIXEL_M), ranges
    # u from the robot towards each object, the robot's point on its capsule.
    np.testing.assert_allclose(pairs[0, 1:4], [1.0, 0.0, 0.0], atol=0.1)
    np.testing.assert_allclose(pairs[1, 1:4], [0.0, 1.0, 0.0], atol=0.1)
    assert pairs[0, 10] == 0.0
    # With the noise model (sigma_z(0.8 m) = 1.5 mm): the least of many noisy
    # points lies within 4 sigma plus a pixel's footprint of the truth.
    noisy = DepthCameraConfig(**OVERHEAD)
    sigma = noisy.depth_sigma_m(0.8)
    ranges, valid, _, _ = _measure(noisy)
    assert np.all(np.abs(ranges - truth) <= 4 * sigma + 1.2 * PIXEL_M), ranges


def test_the_depth_noise_on_a_flat_face_has_the_models_sigma():
    """One rendered frame: the per-pixel depth noise is on, at sigma_z(z).

    The box's top face (z = 0.05 m) faces the overhead camera, which looks
    straight down from 0.8 m: every pixel on it has the rendered depth
    0.75 m, and its deprojected point's world z is 0.8 m - z_C. So
    0.05 m - z_W is the pixel's depth noise alone (the float32 image rounds
    to ~1e-7 m). From the n >= 100 pixels inside the face (1 cm from its
    edges), the sample standard deviation of n Gaussian draws has a relative
    standard error of 1 / sqrt(2 (n - 1)), under 7.1 %: it must match
    sigma_z(0.75 m) within 5 of those (a correct model fails that about once
    in a million frames), and the mean must be within 4 sigma / sqrt(n) of
    0. Without the noise the spread is ~1e-7 m; twice the noise is outside
    the window too. The slow claims test (test_depth_camera_claims.py) was
    the only one that noticed the noise turned off.
    """
    require_egl()
    from pydrake.systems.analysis import Simulator

    camera = DepthCameraConfig(**OVERHEAD)
    # The model's sigma from its own coefficients, not from depth_sigma_m
    # (which a change could zero as well): a + b (z - z_0)^2.
    depth_m = 0.8 - 0.05
    sigma_m = (
        camera.noise_sigma_m
        + camera.noise_quadratic_per_m * (depth_m - camera.noise_reference_depth_m) ** 2
    )
    assert camera.depth_sigma_m(depth_m) == pytest.approx(sigma_m)
    # The shipped cameras use this model: Nguyen et al.'s 1.2 mm + 1.9 mm/m^2.
    assert sigma_m == pytest.approx(0.0012 + 0.0019 * 0.35**2)
    diagram, sensor, _ = _known_scene(camera)
    simulator = Simulator(diagram)
    simulator.Initialize()
    frame = sensor.GetOutputPort("point_cloud").Eval(
        sensor.GetMyContextFromRoot(simulator.get_context())
    )
    box = frame.points_W[frame.point_parts == 1]
    # The top face is x in [-0.05, 0.05], y in [0.14, 0.24] m; its pixels'
    # noise moves them along their near-vertical rays by under 0.2 sigma.
    inside = (np.abs(box[:, 0]) < 0.04) & (np.abs(box[:, 1] - 0.19) < 0.04)
    top = box[inside & (np.abs(box[:, 2] - 0.05) < 0.02)]
    count = top.shape[0]
    assert count >= 100, count
    noise_m = 0.05 - top[:, 2]
    assert abs(noise_m.mean()) <= 4.0 * sigma_m / math.sqrt(count), noise_m.mean()
    spread_m = float(np.std(noise_m, ddof=1))
    assert spread_m == pytest.approx(sigma_m, rel=5.0 / math.sqrt(2.0 * (count - 1))), (
        spread_m,
        sigma_m,
        count,
    )
    for name in ("arm_depth_camera", "arm_depth_camera_tripod", "arm_whole_body_depth_camera"):
        from msea_drake.scenes.arm.scenario import load_arm_scenario

        shipped = load_arm_scenario(name).sensor.camera
        assert shipped.depth_sigma_m(depth_m) == pytest.approx(sigma_m), name


def test_the_self_filter_removes_the_robot():
    require_egl()
    # A segmentation that labels 30 % of the robot's pixels as the person.
    mislabelled = DepthCameraConfig(
        **OVERHEAD, noise_sigma_m=0.0, noise_quadratic_per_m=0.0, mislabel_probability=0.3
    )
    ranges, _, _, truth = _measure(mislabelled)
    assert np.all(ranges < 0.01), ranges  # the robot seen as the person: gap ~ 0
    filtered = DepthCameraConfig(
        **OVERHEAD,
        noise_sigma_m=0.0,
        noise_quadratic_per_m=0.0,
        mislabel_probability=0.3,
        self_filter_margin_m=0.01,
    )
    ranges, valid, _, _ = _measure(filtered)
    np.testing.assert_array_equal(valid, [1.0, 1.0])
    assert np.all(np.abs(ranges - truth) <= 1.2 * PIXEL_M), ranges


@pytest.fixture(scope="module")
def small_camera_scenario():
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    return load_arm_scenario("arm_depth_camera").with_values(
        {"sensor.camera.width_px": 160, "sensor.camera.height_px": 120}
    )


def test_label_derived_region_is_the_parts(small_camera_scenario):
    require_egl()
    from pydrake.systems.analysis import Simulator

    from msea_drake.diagrams.run import start_run
    from msea_drake.scenes.arm.diagram import build_arm_diagram

    built = build_arm_diagram(small_camera_scenario, "MSEA")
    simulator = start_run(built, 0, False)
    assert isinstance(simulator, Simulator)
    simulator.AdvanceTo(0.1)
    sensor = built.stack.sensor
    frame = sensor.GetOutputPort("point_cloud").Eval(
        sensor.GetMyContextFromRoot(simulator.get_context())
    )
    scene = built.scene
    scene_graph = scene.scene_graph
    query = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(simulator.get_context())
    )
    regions = []
    for index, obstacle in enumerate(scene.obstacles):
        points = frame.points_W[frame.point_parts == index]
        assert points.shape[0] > 50
        # Every point of part i lies on part i's capsule (within the noise).
        pose = query.GetPoseInWorld(obstacle.geometry_ids[0])
        shape = scene_graph.model_inspector().GetShape(obstacle.geometry_ids[0])
        distance, _, _ = points_to_capsules(
            points,
            pose.rotation().matrix()[None],
            pose.translation()[None],
            [0.5 * shape.length()],
            [shape.radius()],
        )
        assert np.percentile(np.abs(distance[0]), 95) < 0.01
        regions.append(obstacle.body_region.name)
    # The label gives the region, hence m_H, k and the ISO limits (eq. 10).
    assert regions == ["hand", "forearm"]
    assert math.isfinite(frame.capture_time_s)


def test_closed_loop_run_with_the_camera_is_finite_and_reproducible(small_camera_scenario):
    require_egl()
    from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm

    logs = [
        simulate_arm(build_arm_diagram(small_camera_scenario, "MSEA"), duration_s=0.5)
        for _ in range(2)
    ]
    assert not logs[0].fault_latched
    assert np.all(np.isfinite(logs[0].robot_position_rad))
    np.testing.assert_array_equal(logs[0].robot_position_rad, logs[1].robot_position_rad)


def test_the_drake_deprojection_runs_the_same_closed_loop(small_camera_scenario):
    require_egl()
    from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm

    numpy_log, drake_log = (
        simulate_arm(
            build_arm_diagram(
                small_camera_scenario.with_values({"sensor.camera.deprojection": name}), "MSEA"
            ),
            duration_s=0.3,
        )
        for name in ("numpy", "drake")
    )
    assert not drake_log.fault_latched
    # float32 points (~1e-7 m) move the ranges by as much: the same run.
    np.testing.assert_allclose(
        drake_log.robot_position_rad, numpy_log.robot_position_rad, atol=1e-6
    )


@pytest.mark.slow
def test_the_fitted_capsule_sees_the_hand_the_robot_hides_from_above():
    """The occlusion case (camera over the table): in contact the visible
    points lie on the top of the hand, 4-7 cm from the robot; the remembered
    capsule puts the hidden side back (docs/perception.md)."""
    require_egl()
    from msea_drake.core.depth_geometry import min_distance_to_capsules
    from msea_drake.diagrams.run import start_run
    from msea_drake.perception_evidence import ground_truth_gaps_m
    from msea_drake.scenes.arm.diagram import build_arm_diagram
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    scenario = load_arm_scenario("arm_depth_camera").with_values(
        {"sensor.camera.width_px": 160, "sensor.camera.height_px": 120}
    )
    assert scenario.sensor.camera.range_model == "capsule"
    # MSEA's Panda reaches the hand at ~0.8 s and touches it at 1.25-1.4 s.
    built = build_arm_diagram(scenario, "MSEA")
    simulator = start_run(built, 0, False)
    context = simulator.get_mutable_context()
    sensor = built.stack.sensor
    sensor_context = sensor.GetMyContextFromRoot(context)
    query_port = built.scene.scene_graph.get_query_output_port()
    graph_context = built.scene.scene_graph.GetMyContextFromRoot(context)
    half, radii = sensor._half_lengths, sensor._radii
    period_s = scenario.estimator.sample_period_s
    rows = []
    for step in range(1, 46):  # frames to 1.48 s
        simulator.AdvanceTo(step * period_s - 1e-3 + 1e-6)  # just after the capture
        truth = ground_truth_gaps_m(built.scene, context)[0]
        frame = sensor.GetOutputPort("point_cloud").Eval(sensor_context)
        points = frame.points_W[frame.point_parts == 0]
        # Only frames that saw the hand (an unseen one's range is inferred).
        if truth > 0.01 or frame.valid[0] < 0.5 or frame.unseen_time_s[0] > 0.0:
            continue
        query = query_port.Eval(graph_context)
        poses = [query.GetPoseInWorld(g) for g in sensor.robot_geometry_ids]
        rotations = np.array([pose.rotation().matrix() for pose in poses])
        origins = np.array([pose.translation() for pose in poses])
        nearest_point = min_distance_to_capsules(points, rotations, origins, half, radii).min()
        rows.append((truth, nearest_point, frame.ranges_m[0]))
    rows = np.array(rows)
    assert len(rows) >= 5, rows  # frames within 1 cm of the hand, the hand seen
    truth, nearest_point, measured = rows.T
    # The visible points alone read the hidden side's 2.5 cm or more
    # (measured: 3.2-6.4 cm) ...
    assert np.all(nearest_point - truth > 0.025), rows
    # ... the capsule reads within 1.5 cm (its radius and length each within
    # a pixel's footprint, 8 mm at 1.1 m for 120 rows, and the circle fit;
    # measured: at most 9 mm).
    assert np.all(np.abs(measured - truth) < 0.015), rows


def test_drakes_depth_image_to_point_cloud_gives_the_numpy_points():
    from msea_drake.systems.depth_range_sensor import (
        DrakeDeprojection,
        camera_info,
        camera_pose,
    )

    camera = DepthCameraConfig(
        width_px=64, height_px=48, position_m=(1.3, 0.9, 0.9), target_m=(0.5, 0.2, 0.3)
    )
    info = camera_info(camera)
    X_WC = camera_pose(camera)
    generator = np.random.default_rng(5)
    # 300 distinct pixels (an image holds one depth per pixel).
    pixels = generator.permutation(camera.width_px * camera.height_px)[:300]
    rows, cols = np.divmod(pixels, camera.width_px)
    depth = generator.uniform(0.3, 3.0, 300)
    points_C = deproject(
        rows, cols, depth, (info.focal_x(), info.focal_y()), (info.center_x(), info.center_y())
    )
    expected_W = points_C @ X_WC.rotation().matrix().T + X_WC.translation()
    drake_W = DrakeDeprojection(info, X_WC).points_W(rows, cols, depth)
    assert drake_W.shape == expected_W.shape
    # Drake's PointCloud holds float32 (and the depth image too): ~1e-7
    # relative, a few 1e-7 m at 3 m. A pixel's footprint there is ~40 mm.
    np.testing.assert_allclose(drake_W, expected_W, atol=2e-6)


def test_the_deprojection_key_is_validated():
    with pytest.raises(ValueError, match=r"sensor\.camera\.deprojection"):
        DepthCameraConfig(deprojection="opencv")
