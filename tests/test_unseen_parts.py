"""Unseen is not free: a part the camera saw and lost keeps a range that shrinks.

The depth range sensor (msea_drake.systems.depth_range_sensor), rendered,
on a robot capsule and a person sphere 0.1 m from it, with an overhead
camera:

- an object moved between the camera and the sphere hides it: the sphere's
  range is then its last points' range less v_h times the time unseen,
  still valid, and ``unseen_time_s`` counts; once the object moves away the
  range is measured again;
- the person walks out of view and back: the same while out of view, the
  range falls to 0 (possibly adjacent) and no lower, and it is measured
  again on the person's return;
- with ``unseen_human_speed_m_per_s: null`` a lost part is invalid (the
  estimator's fail-safe then reads it as adjacent).
"""

import math

import numpy as np
import pytest
from pydrake.geometry import Box, Capsule, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction
from pydrake.multibody.tree import PrismaticJoint, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource
from test_depth_camera import OVERHEAD, require_egl

from msea_drake.core.depth_camera import DepthCameraConfig
from msea_drake.systems.depth_range_sensor import (
    DepthRangeSensor,
    add_depth_camera,
    camera_pose,
    capsule_parameters,
)

FRAME_PERIOD_S = 0.05
#: Slow enough that a few frames unseen stay above 0 from a 0.1 m gap.
HUMAN_SPEED_M_PER_S = 0.25
#: test_depth_camera's overhead camera, over the sphere, without noise.
CAMERA = {
    **OVERHEAD,
    "position_m": (0.1, 0.0, 0.8),
    "target_m": (0.1, 0.0, 0.0),
    "noise_sigma_m": 0.0,
    "noise_quadratic_per_m": 0.0,
}
#: Where the occluder and the sphere are moved to leave the camera's view (m).
AWAY_M = 3.0


def _scene(camera: DepthCameraConfig):
    """Robot capsule at the origin; person sphere (R 6 cm) at x = 0.2 m on a
    prismatic x joint; an occluder plate at z = 0.4 m on another."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    inertia = SpatialInertia.SolidSphereWithMass(1.0, 0.1)
    friction = CoulombFriction(0.5, 0.5)
    robot = plant.AddRigidBody("robot", inertia)
    plant.WeldFrames(plant.world_frame(), robot.body_frame(), RigidTransform())
    plant.RegisterVisualGeometry(robot, RigidTransform(), Capsule(0.04, 0.4), "robot", [1, 1, 1, 1])
    plant.RegisterCollisionGeometry(robot, RigidTransform(), Capsule(0.04, 0.4), "robot", friction)
    joints = {}
    for name, shape, height_m in (
        ("sphere", Sphere(0.06), 0.0),
        ("occluder", Box(0.3, 0.3, 0.02), 0.4),
    ):
        body = plant.AddRigidBody(name, inertia)
        joints[name] = plant.AddJoint(
            PrismaticJoint(
                name,
                plant.world_frame(),
                body.body_frame(),
                [1.0, 0.0, 0.0],
            )
        )
        X = RigidTransform([0.0, 0.0, height_m])
        plant.RegisterVisualGeometry(body, X, shape, name, [0.8, 0.6, 0.5, 1.0])
        plant.RegisterCollisionGeometry(body, X, shape, name, friction)
        joints[name + "_body"] = body
    plant.Finalize()
    robot_ids = tuple(plant.GetCollisionGeometriesForBody(robot))
    rgbd = add_depth_camera(builder, scene_graph, camera)
    half, radii = capsule_parameters(scene_graph.model_inspector(), robot_ids)
    labels = ((int(joints["sphere_body"].index()),),)
    sensor = builder.AddSystem(
        DepthRangeSensor(
            camera, camera_pose(camera), robot_ids, half, radii, labels, FRAME_PERIOD_S
        )
    )
    builder.Connect(scene_graph.get_query_output_port(), sensor.GetInputPort("geometry_query"))
    builder.Connect(rgbd.depth_image_32F_output_port(), sensor.GetInputPort("depth_image"))
    builder.Connect(rgbd.label_image_output_port(), sensor.GetInputPort("label_image"))
    seed = builder.AddSystem(ConstantVectorSource([0.25]))
    builder.Connect(seed.get_output_port(), sensor.GetInputPort("seed_uniform"))
    return builder.Build(), plant, sensor, joints


class _Run:
    """Steps the rendered scene frame by frame, moving the sphere and the occluder."""

    def __init__(self, speed_m_per_s):
        camera = DepthCameraConfig(**CAMERA, unseen_human_speed_m_per_s=speed_m_per_s)
        self.diagram, self.plant, self.sensor, self.joints = _scene(camera)
        self.simulator = Simulator(self.diagram)
        self.place(sphere_m=0.2, occluder_m=AWAY_M)
        self.simulator.Initialize()

    def place(self, *, sphere_m, occluder_m):
        context = self.plant.GetMyMutableContextFromRoot(self.simulator.get_mutable_context())
        self.joints["sphere"].set_translation(context, sphere_m)
        self.joints["occluder"].set_translation(context, occluder_m)

    def at(self, time_s):
        """(range (m), valid, unseen time (s)) after the frame at ``time_s``."""
        self.simulator.AdvanceTo(time_s + 1e-6)
        context = self.sensor.GetMyContextFromRoot(self.simulator.get_context())
        read = lambda name: float(self.sensor.GetOutputPort(name).Eval(context)[0])  # noqa: E731
        return read("range_m"), read("valid"), read("unseen_time_s")


def _unseen_ranges(run, frames) -> np.ndarray:
    """The ranges (m) of frames ``frames`` (k T_s), each valid and unseen since t = 0."""
    ranges = []
    for frame in frames:
        range_m, valid, unseen_s = run.at(frame * FRAME_PERIOD_S)
        assert valid == 1.0 and unseen_s == pytest.approx(frame * FRAME_PERIOD_S)
        ranges.append(range_m)
    return np.array(ranges)


def _assert_measured_again(run, frame, seen_m):
    range_m, valid, unseen_s = run.at(frame * FRAME_PERIOD_S)
    assert valid == 1.0 and unseen_s == 0.0
    assert range_m == pytest.approx(seen_m, abs=1e-9)


def test_an_occluded_part_keeps_a_range_that_shrinks_at_the_human_speed():
    require_egl()
    run = _Run(HUMAN_SPEED_M_PER_S)
    seen_m, valid, unseen_s = run.at(0.0)
    assert valid == 1.0 and unseen_s == 0.0
    assert seen_m == pytest.approx(0.1, abs=0.01)
    # The plate slides over the sphere: hidden from the next frame on.
    run.place(sphere_m=0.2, occluder_m=0.2)
    frames = np.arange(1, 4)
    # The same points from the same robot pose: exactly v_h t nearer.
    np.testing.assert_allclose(
        _unseen_ranges(run, frames),
        seen_m - HUMAN_SPEED_M_PER_S * FRAME_PERIOD_S * frames,
        atol=1e-9,
    )
    # The plate leaves: measured again, as before.
    run.place(sphere_m=0.2, occluder_m=AWAY_M)
    _assert_measured_again(run, 4, seen_m)


def test_a_person_who_walks_out_of_view_and_back():
    require_egl()
    run = _Run(HUMAN_SPEED_M_PER_S)
    seen_m, _, _ = run.at(0.0)
    run.place(sphere_m=AWAY_M, occluder_m=AWAY_M)
    frames = np.arange(1, 11)
    ranges = _unseen_ranges(run, frames)
    expected = np.maximum(seen_m - HUMAN_SPEED_M_PER_S * FRAME_PERIOD_S * frames, 0.0)
    np.testing.assert_allclose(ranges, expected, atol=1e-9)
    assert ranges[-1] == 0.0  # possibly adjacent, and no lower
    run.place(sphere_m=0.2, occluder_m=AWAY_M)
    _assert_measured_again(run, 11, seen_m)


def test_without_a_human_speed_a_lost_part_is_invalid():
    require_egl()
    run = _Run(None)
    run.at(0.0)
    run.place(sphere_m=AWAY_M, occluder_m=AWAY_M)
    range_m, valid, unseen_s = run.at(FRAME_PERIOD_S)
    assert valid == 0.0 and math.isnan(range_m)
    assert unseen_s == pytest.approx(FRAME_PERIOD_S)


def test_the_human_speed_key_is_validated():
    with pytest.raises(ValueError, match=r"sensor\.camera\.unseen_human_speed_m_per_s"):
        DepthCameraConfig(unseen_human_speed_m_per_s=0.0)
    assert DepthCameraConfig().unseen_human_speed_m_per_s == 2.0
