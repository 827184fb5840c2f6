"""The depth camera's view in Meshcat: the person's points by part, and the frustum.

:class:`PointCloudVisualizer` reads the ``point_cloud`` output of
``depth_range_sensor.DepthRangeSensor`` (the published
:class:`~msea_drake.systems.depth_range_sensor.DepthFrame`: the person's
points after the segmentation and the self-filter, each with its part) and
draws, under its prefix (default ``/msea/camera``):

- ``frustum``: the camera's field of view as line segments, from the optical
  centre to the image corners at the target's depth and the rectangle there
  (drawn once, at initialization);
- ``cloud``: the points of the newest published frame, one colour per person
  part (:data:`PART_COLORS_RGB`, in the scene's obstacle order; the colours
  say nothing about the stage).

Live (``msea-drake view arm``) each new frame replaces the object at
``{prefix}/cloud/points``. A Meshcat recording (``replay.html``) cannot
animate an object's geometry, only its properties, so with
:meth:`PointCloudVisualizer.record_frames` each frame becomes its own object
``{prefix}/cloud/frame_<capture ms>``, hidden at t = 0 and shown from its
publication to the next one's (the ``visible`` property at the Context's
time). The replay's size is kept by a point budget: at most
``max_points_per_frame`` points per frame, a regular subsample of the
frame's points (every part keeps its share).

The only Python state is the drawing's bookkeeping (the last frame drawn and
its path), reset at each initialization.
"""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat, Rgba
from pydrake.perception import BaseField, Fields, PointCloud
from pydrake.systems.framework import EventStatus, LeafSystem

from msea_drake.core.depth_camera import DepthCameraConfig
from msea_drake.core.validation import require_int_at_least, require_positive
from msea_drake.systems.depth_range_sensor import DepthFrame

#: The points' colours per part, cycled (0-1): orange, blue, green, purple,
#: teal, red (distinct from the skin colour and the stage colours' greens).
PART_COLORS_RGB = (
    (1.0, 0.45, 0.0),
    (0.1, 0.35, 1.0),
    (0.0, 0.7, 0.2),
    (0.6, 0.1, 0.8),
    (0.0, 0.7, 0.7),
    (0.85, 0.0, 0.1),
)
#: The frustum's colour and line width (pixels; WebGL may draw 1).
FRUSTUM_RGBA = (0.2, 0.2, 0.2, 0.8)
FRUSTUM_LINE_WIDTH_PX = 2.0
#: The depth camera's points in a replay, over all frames: ~32 bytes each in
#: the HTML (float32 position and colour, base64; measured with
#: ``Meshcat.StaticHtml``), so 250 000 points are ~8 MB of the 20 MB
#: ``MAX_REPLAY_BYTES`` (a 6 s run at 30 Hz: ~1370 points per frame).
REPLAY_CLOUD_POINTS = 250_000
#: Drawn point size (m): large enough to read at the replay's framing (the
#: points are a subsample, ~1 cm apart on the hand).
POINT_SIZE_M = 0.01


def frustum_segments_m(camera: DepthCameraConfig, X_WC, depth_m: float):
    """The frustum's 8 line segments (world, m): 4 edges and the far rectangle.

    Args:
        camera: the camera (resolution and vertical field of view).
        X_WC: its pose (RigidTransform).
        depth_m: z_C of the far rectangle (m), > 0.

    Returns:
        (start (3, 8), end (3, 8)) in m.
    """
    require_positive("depth_m", depth_m)
    half_y = depth_m * math.tan(0.5 * camera.fov_y_rad)
    half_x = half_y * camera.width_px / camera.height_px
    signs = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    corners_C = np.column_stack([signs * (half_x, half_y), np.full(4, depth_m)])
    rotation = X_WC.rotation().matrix()
    origin = X_WC.translation()
    corners_W = corners_C @ rotation.T + origin
    start = np.vstack([np.tile(origin, (4, 1)), corners_W])
    end = np.vstack([corners_W, np.roll(corners_W, -1, axis=0)])
    return np.asfortranarray(start.T), np.asfortranarray(end.T)


def subsample_indices(count: int, limit: int) -> np.ndarray:
    """At most ``limit`` indices of ``count`` points, evenly spread (a regular stride)."""
    if count <= limit:
        return np.arange(count)
    return np.linspace(0, count - 1, limit).round().astype(np.int64)


def make_cloud(frame: DepthFrame, limit: int) -> PointCloud:
    """A coloured Drake PointCloud of a frame's points (at most ``limit``)."""
    chosen = subsample_indices(frame.points_W.shape[0], limit)
    cloud = PointCloud(len(chosen), Fields(BaseField.kXYZs | BaseField.kRGBs))
    if len(chosen):
        cloud.mutable_xyzs()[:] = frame.points_W[chosen].T
        palette = (255.0 * np.array(PART_COLORS_RGB)).round().astype(np.uint8)
        parts = np.asarray(frame.point_parts[chosen], dtype=np.int64) % len(palette)
        cloud.mutable_rgbs()[:] = palette[parts].T
    return cloud


class PointCloudVisualizer(LeafSystem):
    """Draws the camera's person points and its frustum (module doc).

    Input ports:
        point_cloud: the DepthRangeSensor's ``point_cloud`` (a DepthFrame).
    """

    def __init__(
        self,
        meshcat: Meshcat,
        camera: DepthCameraConfig,
        X_WC,
        *,
        prefix: str = "/msea/camera",
        publish_period_s: float = 1.0 / 32.0,
        max_points_per_frame: int = 4000,
        frustum_depth_m: float | None = None,
    ):
        """See the class doc.

        Args:
            meshcat: where to draw.
            camera: the ``sensor.camera`` section.
            X_WC: the camera's pose in world.
            prefix: the Meshcat path of the drawing.
            publish_period_s: > 0, how often a new frame is looked for (s).
            max_points_per_frame: >= 1, the points drawn per frame at most.
            frustum_depth_m: > 0, the far rectangle's depth z_C (m); None:
                the target's (``camera.target_m``).
        """
        super().__init__()
        self._meshcat = meshcat
        self._camera = camera
        self._X_WC = X_WC
        self._prefix = prefix
        self._limit = require_int_at_least("max_points_per_frame", max_points_per_frame, 1)
        if frustum_depth_m is None:
            frustum_depth_m = float(np.linalg.norm(np.subtract(camera.target_m, camera.position_m)))
        self._frustum_depth_m = require_positive("frustum_depth_m", frustum_depth_m)
        self._record = False
        self._drawn = (None, None)  # (capture time (s), path) of the frame shown
        empty = DepthFrame(
            -math.inf, np.zeros(0), np.zeros(0), np.zeros(0), np.zeros((0, 3)), np.zeros(0)
        )
        self._cloud_port = self.DeclareAbstractInputPort("point_cloud", AbstractValue.Make(empty))
        self.DeclarePeriodicPublishEvent(
            require_positive("publish_period_s", publish_period_s), 0.0, self._publish
        )
        self.DeclareInitializationPublishEvent(self._initialize)
        self.DeclareForcedPublishEvent(self._publish)

    def path(self, name: str) -> str:
        """The Meshcat path of ``frustum`` or ``cloud``."""
        return f"{self._prefix}/{name}"

    @property
    def max_points_per_frame(self) -> int:
        """The points drawn per frame at most."""
        return self._limit

    def record_frames(self, max_points_per_frame: int | None = None) -> None:
        """Draws every frame as its own object for a recording (module doc).

        Args:
            max_points_per_frame: >= 1, the per-frame point budget of the
                recording (None: keep the constructor's).
        """
        self._record = True
        if max_points_per_frame is not None:
            self._limit = require_int_at_least("max_points_per_frame", max_points_per_frame, 1)

    def _initialize(self, context):
        start, end = frustum_segments_m(self._camera, self._X_WC, self._frustum_depth_m)
        self._meshcat.SetLineSegments(
            self.path("frustum"), start, end, FRUSTUM_LINE_WIDTH_PX, Rgba(*FRUSTUM_RGBA)
        )
        self._drawn = (None, None)
        return self._publish(context)

    def _publish(self, context):
        frame = self._cloud_port.Eval(context)
        capture_s = frame.capture_time_s
        if not math.isfinite(capture_s) or capture_s == self._drawn[0]:
            return EventStatus.Succeeded()
        meshcat = self._meshcat
        cloud = make_cloud(frame, self._limit)
        time_s = context.get_time()
        if not self._record:
            path = self.path("cloud/points")
            meshcat.SetObject(path, cloud, POINT_SIZE_M)
        else:
            path = self.path(f"cloud/frame_{round(1e3 * capture_s):07d}")
            meshcat.SetObject(path, cloud, POINT_SIZE_M)
            meshcat.SetProperty(path, "visible", False, 0.0)
            meshcat.SetProperty(path, "visible", True, time_s)
            previous = self._drawn[1]
            if previous is not None:
                meshcat.SetProperty(previous, "visible", False, time_s)
        self._drawn = (capture_s, path)
        return EventStatus.Succeeded()
