"""The depth camera's second view in Meshcat (msea_drake/perception/cloud_visualizer.py).

The visualizer's drawing is checked on given frames (no rendering); one short
replay with the camera (EGL; skips without it, fails under CI=true) checks
that the arm's replay carries the cloud and the frustum within its size cap.
"""

import math

import numpy as np
import pytest
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.math import RigidTransform

from msea_drake.core.depth_camera import DepthCameraConfig
from msea_drake.perception.cloud_visualizer import (
    PART_COLORS_RGB,
    PointCloudVisualizer,
    frustum_segments_m,
    make_cloud,
    subsample_indices,
)
from msea_drake.systems.depth_range_sensor import DepthFrame, camera_pose


@pytest.fixture(scope="module")
def meshcat():
    return Meshcat(MeshcatParams(host="localhost", port=0))


#: A camera 1.2 m above the table, looking down (the poses are the scene's to
#: give: DepthCameraConfig's default is placed by the arm scenario).
OVERHEAD_POSE = dict(position_m=(0.5, 0.2, 1.5), target_m=(0.5, 0.2, 0.3))


def _frame(capture_s: float, count: int = 30) -> DepthFrame:
    points = np.column_stack([np.linspace(0.0, 0.3, count), np.zeros(count), np.zeros(count)])
    return DepthFrame(capture_s, np.zeros(2), np.ones(2), np.zeros(2), points, np.arange(count) % 2)


def test_frustum_spans_the_field_of_view():
    camera = DepthCameraConfig(width_px=320, height_px=240, fov_y_rad=0.9, **OVERHEAD_POSE)
    X_WC = camera_pose(camera)
    start, end = frustum_segments_m(camera, X_WC, 1.0)
    assert start.shape == end.shape == (3, 8)
    origin = np.asarray(camera.position_m)
    rays = end[:, :4].T - origin
    np.testing.assert_allclose(start[:, :4].T, np.tile(origin, (4, 1)))

    # The corners (-x,-y), (x,-y), (x,y), (-x,y): rays 1 and 2 span the
    # vertical field of view, rays 0 and 1 the horizontal one (4:3).
    def angle(a, b):
        return math.acos(a @ b / np.linalg.norm(a) / np.linalg.norm(b))

    half_y = math.tan(0.45)
    corner = math.hypot(half_y * 4 / 3, 1.0)
    assert angle(rays[1], rays[2]) == pytest.approx(2 * math.atan(half_y / corner), rel=1e-9)
    assert angle(rays[0], rays[1]) == pytest.approx(
        2 * math.atan(half_y * 4 / 3 / math.hypot(half_y, 1.0)), rel=1e-9
    )
    # The far rectangle lies at z_C = 1 m along the optical axis.
    axis = X_WC.rotation().matrix()[:, 2]
    np.testing.assert_allclose((end[:, 4:].T - origin) @ axis, 1.0, atol=1e-12)


def test_cloud_is_coloured_by_part_and_subsampled():
    frame = _frame(0.0, count=101)
    cloud = make_cloud(frame, 10)
    assert cloud.size() == 10
    palette = np.round(255 * np.array(PART_COLORS_RGB[:2])).astype(int)
    colours = cloud.rgbs().T.astype(int)
    # Regular stride over the points: both parts keep their share.
    chosen = subsample_indices(101, 10)
    np.testing.assert_array_equal(colours, palette[chosen % 2])
    np.testing.assert_allclose(cloud.xyzs().T, frame.points_W[chosen], atol=1e-6)
    assert subsample_indices(5, 10).tolist() == [0, 1, 2, 3, 4]


def _visualizer(meshcat, prefix):
    camera = DepthCameraConfig(**OVERHEAD_POSE)
    system = PointCloudVisualizer(meshcat, camera, camera_pose(camera), prefix=prefix)
    context = system.CreateDefaultContext()
    return system, context


def test_live_view_adds_the_cloud_and_the_frustum(meshcat):
    system, context = _visualizer(meshcat, "/test/live")
    system.GetInputPort("point_cloud").FixValue(context, _frame(-math.inf))
    system.ForcedPublish(context)
    # No frame yet: no cloud (nothing invented before the first capture).
    assert not meshcat.HasPath("/test/live/cloud/points")
    system.GetInputPort("point_cloud").FixValue(context, _frame(0.1))
    system.ForcedPublish(context)
    assert meshcat.HasPath("/test/live/cloud/points")
    # The frustum is drawn at initialization (a Simulator's Initialize).
    from pydrake.common.value import AbstractValue
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantValueSource

    builder = DiagramBuilder()
    camera = DepthCameraConfig(**OVERHEAD_POSE)
    cloud = builder.AddSystem(
        PointCloudVisualizer(meshcat, camera, RigidTransform(), prefix="/test/init")
    )
    source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(_frame(0.0))))
    builder.Connect(source.get_output_port(), cloud.GetInputPort("point_cloud"))
    Simulator(builder.Build()).Initialize()
    assert meshcat.HasPath("/test/init/frustum")
    assert meshcat.HasPath("/test/init/cloud/points")


def test_recording_keeps_one_object_per_frame(meshcat):
    system, context = _visualizer(meshcat, "/test/record")
    system.record_frames(max_points_per_frame=7)
    assert system.max_points_per_frame == 7
    port = system.GetInputPort("point_cloud")
    for capture_s in (0.032, 0.065, 0.065, 0.098):
        port.FixValue(context, _frame(capture_s))
        context.SetTime(capture_s + 0.001)
        system.ForcedPublish(context)
    for name in ("frame_0000032", "frame_0000065", "frame_0000098"):
        assert meshcat.HasPath(f"/test/record/cloud/{name}"), name
    assert not meshcat.HasPath("/test/record/cloud/points")
    with pytest.raises(ValueError, match="max_points_per_frame"):
        system.record_frames(max_points_per_frame=0)


@pytest.mark.slow
def test_camera_replay_has_the_cloud_within_the_size_cap(tmp_path):
    from test_depth_camera import require_egl

    require_egl()
    from msea_drake.scenes.arm.job import MAX_REPLAY_BYTES, write_replay
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    scenario = load_arm_scenario("arm_depth_camera").with_values(
        {"duration_s": 0.3, "sensor.camera.width_px": 160, "sensor.camera.height_px": 120}
    )
    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    path = write_replay(scenario, tmp_path / "replay.html", meshcat=meshcat)
    assert path.stat().st_size <= MAX_REPLAY_BYTES
    assert meshcat.HasPath("/msea/camera/frustum")
    # Frames at k T_s - 1 ms (the first at 0): 0, 32 and 65 ms, ...
    for name in ("frame_0000000", "frame_0000032", "frame_0000065"):
        assert meshcat.HasPath(f"/msea/camera/cloud/{name}"), name
