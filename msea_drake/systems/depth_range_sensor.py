"""A depth camera as the stack's range sensor: d_S, u and the witness points
from rendered depth pixels, never from SceneGraph's distances.

``add_depth_range_sensor(builder, scene, stack)`` adds Drake's ``RgbdSensor``
(RenderEngineVtk; headless over EGL) at ``sensor.camera``'s pose and a
:class:`DepthRangeSensor` with the same ports as
``msea_drake.systems.range_sensor.RangeSensor`` (``range_m``, ``valid``,
``closest_pairs``, ``contact_normal_W``, ``robot_witness_W``,
``obstacle_witness_W``), so the PerceptionEstimator (eq. 11), the StageFsm
(eq. 7, the bubble of eq. 10) and the controllers run unchanged on it.

Per frame (every T_s, just before the estimator samples):

1. the depth image z_C (m) and the label image are rendered (the label image
   stands in for a person-segmentation network: each person part's visual
   geometry carries its body's RenderLabel; an optional mislabel rate);
2. per pixel, depth noise sigma_z(z) (``msea_drake.core.depth_camera``),
   dropouts, and the pixels of each person part deprojected to world points
   (pinhole model, ``depth_geometry.deproject``);
3. optionally the self-filter drops points within a margin of the robot's
   own collision capsules (posed by forward kinematics, the robot's
   proprioception);
4. per part: the range is the least signed distance from the robot's
   collision capsules to the part's points (``depth_geometry.closest_to_capsules``,
   vectorised numpy), which also gives the robot's closest point (and its
   capsule), and u from it towards the person's point. Fewer than
   ``min_points`` points (occluded, out of view) on a part seen before: its
   last points are kept, and the range is their distance from the robot's
   pose now, less ``unseen_human_speed_m_per_s`` times the time unseen (not
   below 0): unseen is not free, the part may have come that much closer
   (``unseen_time_s`` says which parts are inferred so). A part never seen,
   or with that speed None: ``valid`` = 0 and the part's geometry row is held
   (NaN before any), so the estimator's staleness fail-safe reads "collision
   expected".
5. per part with at least ``fit_min_points`` points: a capsule fitted to
   them (``depth_geometry.fit_capsule``) updates the part's remembered shape
   (axis, radius, visible length; ``depth_geometry.update_shape_memory``), which
   gives the bubble's curvature C_r = 1 / r and meeting angle phi (eq. 10;
   ``bubble_shape``); with ``range_model: capsule`` the remembered capsule
   is placed on this frame's points and the range is the lesser of the
   points' and the capsule's (``depth_geometry.place_remembered_capsule``).

The relative velocity is the estimator's, from the differenced ranges
(Remark 2). A frame captured at t_c is published at t_c + ``latency_s``.
Randomness: one uniform sample per frame from a ``RandomSource`` seeds the
frame's numpy generator, so ``diagram.SetRandomContext`` makes a run
reproducible, as with the geometry sensor.
"""

import dataclasses
import math

import numpy as np
from pydrake.common import RandomDistribution
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    Capsule,
    ClippingRange,
    DepthRange,
    DepthRenderCamera,
    MakeRenderEngineVtk,
    QueryObject,
    RenderCameraCore,
    RenderEngineVtkParams,
    RenderLabel,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder, EventStatus, LeafSystem
from pydrake.systems.primitives import RandomSource
from pydrake.systems.sensors import CameraInfo, ImageDepth32F, ImageLabel16I, RgbdSensor

from msea_drake.core.depth_camera import DepthCameraConfig
from msea_drake.core.depth_geometry import (
    SHAPE_MEMORY_SIZE,
    closest_to_capsules,
    deproject,
    fit_capsule,
    look_at_rotation,
    meeting_angle_rad,
    min_distance_to_capsules,
    place_remembered_capsule,
    update_shape_memory,
)
from msea_drake.core.depth_segmentation import drop_isolated_labels
from msea_drake.systems.range_sensor import CLOSEST_PAIR_SIZE

#: The renderer ``add_depth_range_sensor`` adds to the SceneGraph.
RENDERER_NAME = "msea_depth_vtk"
#: Labels >= this are Drake's reserved ones (empty, don't care, ...): no surface.
_RESERVED_LABEL = int(RenderLabel.kUnspecified)
_SUCCEEDED = EventStatus.Succeeded()


@dataclasses.dataclass(frozen=True)
class DepthFrame:
    """One processed camera frame.

    Attributes:
        capture_time_s: when it was rendered (s).
        ranges_m: per part the range (m), NaN where invalid.
        valid: per part 1.0 or 0.0.
        rows: per part a ``CLOSEST_PAIR_FIELDS`` row (held where invalid).
        points_W: the person's points (M, 3) (m), world, after filtering.
        point_parts: each point's part index (M,).
        render_time_s: wall time of the rendering (s).
        process_time_s: wall time of the rest (s).
        shape_memory: per part its remembered shape (N, 5)
            (``depth_geometry.update_shape_memory``: axis, radius, visible
            length; NaN before a fit), carried from frame to frame; None:
            nothing remembered.
        bubble_shape: per part [C_r (1/m), phi (rad)] for eq. (10) (N, 2),
            NaN where the scenario's values apply; None: all NaN.
        capsules: per part the placed capsule [centre (3), axis (3), half
            length, radius] (N, 8) (m), NaN where none; None: none.
        seen_points: per part the points (M_i, 3) (m, world) of the last
            frame that saw it (at most ``SEEN_POINTS_KEPT``), None where
            never seen; None: none yet.
        seen_time_s: per part the capture time (s) of that frame (N,), NaN
            where never seen; None: none yet.
        capsule_correction_m: per part the range (m) the placed capsule took
            off the points' range in that frame (<= 0) (N,); None: zeros.
    """

    capture_time_s: float
    ranges_m: np.ndarray
    valid: np.ndarray
    rows: np.ndarray
    points_W: np.ndarray
    point_parts: np.ndarray
    render_time_s: float = 0.0
    process_time_s: float = 0.0
    shape_memory: np.ndarray | None = None
    bubble_shape: np.ndarray | None = None
    capsules: np.ndarray | None = None
    seen_points: tuple | None = None
    seen_time_s: np.ndarray | None = None
    capsule_correction_m: np.ndarray | None = None

    @property
    def unseen_time_s(self) -> np.ndarray | None:
        """Per part the time (s) since it was last seen (N): 0 where seen in
        this frame, NaN where never seen (its range then inferred,
        ``DepthCameraConfig.unseen_human_speed_m_per_s``); None: none yet."""
        if self.seen_time_s is None:
            return None
        return self.capture_time_s - self.seen_time_s


#: At most this many points of a part are kept from the last frame that saw
#: it (a regular subsample), for its inferred range while unseen.
SEEN_POINTS_KEPT = 500


def camera_pose(camera: DepthCameraConfig) -> RigidTransform:
    """X_WC of the camera (``position_m`` looking at ``target_m``).

    Raises:
        ValueError: for a camera the scene has not placed (``position_m``
            None): the scenario places it first (``ArmScenario.sensor_config``).
    """
    if not camera.is_placed:
        raise ValueError(
            "sensor.camera.position_m = None is not allowed here: this scene does not place "
            "the camera; give sensor.camera.position_m and target_m"
        )
    rotation = look_at_rotation(camera.position_m, camera.target_m)
    return RigidTransform(RotationMatrix(rotation), np.asarray(camera.position_m))


def camera_info(camera: DepthCameraConfig) -> CameraInfo:
    """The camera's intrinsics (Drake's CameraInfo: square pixels, centred)."""
    return CameraInfo(camera.width_px, camera.height_px, camera.fov_y_rad)


def capsule_parameters(inspector, geometry_ids) -> tuple[np.ndarray, np.ndarray]:
    """(half lengths (K,), radii (K,)) (m) of the robot's collision geometries.

    Raises:
        ValueError: for a shape other than a capsule or a sphere.
    """
    half_lengths, radii = [], []
    for geometry_id in geometry_ids:
        shape = inspector.GetShape(geometry_id)
        if isinstance(shape, Capsule):
            half_lengths.append(0.5 * shape.length())
            radii.append(shape.radius())
        elif isinstance(shape, Sphere):
            half_lengths.append(0.0)
            radii.append(shape.radius())
        else:
            raise ValueError(
                f"sensor.kind = 'depth_camera' is not allowed with the robot geometry "
                f"{inspector.GetName(geometry_id)!r} ({type(shape).__name__}): the point-to-"
                "geometry distance supports capsules and spheres (robot.collision: capsules)"
            )
    return np.array(half_lengths), np.array(radii)


class DepthRangeSensor(LeafSystem):
    """Ranges, contact axes and witness points from depth and label images.

    Input ports:
        geometry_query: SceneGraph's QueryObject, read only for the robot's
            own geometry poses (forward kinematics; no distance query).
        depth_image: ImageDepth32F, z_C (m) per pixel.
        label_image: ImageLabel16I, the segmentation.
        seed_uniform: one uniform sample in [0, 1) per frame (size 1).

    Output ports (N parts): ``range_m`` (m, NaN where invalid), ``valid``,
    ``closest_pairs`` (N rows of ``CLOSEST_PAIR_FIELDS``),
    ``contact_normal_W``, ``robot_witness_W``, ``obstacle_witness_W`` (3 N),
    ``capture_time_s`` (1: the published frame's capture time, -inf before
    any), ``bubble_shape`` (2 N: per part [C_r (1/m), phi (rad)] for the
    StageFsm's eq. (10), NaN where the scenario's values apply) and
    ``point_cloud`` (abstract: the published :class:`DepthFrame`).
    """

    def __init__(
        self,
        camera: DepthCameraConfig,
        X_WC: RigidTransform,
        robot_geometry_ids,
        robot_half_lengths_m,
        robot_radii_m,
        part_labels,
        frame_period_s: float,
        capture_lead_s: float = 0.0,
    ) -> None:
        """Builds the sensor.

        Args:
            camera: the ``sensor.camera`` section.
            X_WC: the camera's pose in world.
            robot_geometry_ids: the robot's collision geometries (K).
            robot_half_lengths_m: their capsules' half lengths (K,) (m).
            robot_radii_m: their radii (K,) (m).
            part_labels: per person part its RenderLabels (ints).
            frame_period_s: T_s (s), > 0.
            capture_lead_s: frames are captured at k T_s - lead (the first
                at 0), in [0, T_s): a lead of one control tick lets an
                estimator sampling at k T_s read that frame.
        """
        super().__init__()
        if not frame_period_s > 0.0:
            raise ValueError(f"frame_period_s = {frame_period_s!r} is out of range: it must be > 0")
        if not 0.0 <= capture_lead_s < frame_period_s:
            raise ValueError(
                f"capture_lead_s = {capture_lead_s!r} is out of range: it must lie in "
                f"[0, {frame_period_s!r})"
            )
        self._camera = camera
        self._X_WC = X_WC
        self._R_WC = X_WC.rotation().matrix()
        self._p_WC = X_WC.translation().copy()
        info = camera_info(camera)
        self._focal = (info.focal_x(), info.focal_y())
        self._center = (info.center_x(), info.center_y())
        self._converter = None
        if camera.deprojection == "drake":
            self._converter = DrakeDeprojection(info, X_WC)
        self._robot_geometry_ids = tuple(robot_geometry_ids)
        self._half_lengths = np.asarray(robot_half_lengths_m, dtype=float)
        self._radii = np.asarray(robot_radii_m, dtype=float)
        self._part_labels = tuple(tuple(int(label) for label in labels) for labels in part_labels)
        count = len(self._part_labels)
        if count < 1:
            raise ValueError("part_labels = () is not allowed: give at least one person part")
        # Label -> part index (-1: not the person).
        self._lookup = np.full(1 << 15, -1, dtype=np.int64)
        for index, labels in enumerate(self._part_labels):
            self._lookup[list(labels)] = index
        self._query_port = self.DeclareAbstractInputPort(
            "geometry_query", AbstractValue.Make(QueryObject())
        )
        self._depth_port = self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F())
        )
        self._label_port = self.DeclareAbstractInputPort(
            "label_image", AbstractValue.Make(ImageLabel16I())
        )
        self._seed_port = self.DeclareVectorInputPort("seed_uniform", 1)
        empty = self._empty_frame()
        self._frames_index = self.DeclareAbstractState(AbstractValue.Make((empty,)))
        self.DeclareInitializationUnrestrictedUpdateEvent(self._capture)
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            frame_period_s, frame_period_s - capture_lead_s, self._capture
        )
        self._latency_s = camera.latency_s
        self._frame_period_s = frame_period_s
        self.render_times_s = []
        self.process_times_s = []
        prerequisites = {self.time_ticket(), self.abstract_state_ticket(self._frames_index)}
        self._published = self.DeclareCacheEntry(
            description="the published DepthFrame",
            value_producer=_producer(empty, self._calc_published),
            prerequisites_of_calc=prerequisites,
        )
        ticket = {self._published.ticket()}

        def vector(name, size, read):
            self.DeclareVectorOutputPort(
                name,
                size,
                lambda context, output: output.SetFromVector(read(self._published.Eval(context))),
                prerequisites_of_calc=ticket,
            )

        rows = lambda frame: frame.rows.reshape(count, CLOSEST_PAIR_SIZE)  # noqa: E731
        vector("range_m", count, lambda frame: frame.ranges_m)
        vector("valid", count, lambda frame: frame.valid)
        vector("closest_pairs", CLOSEST_PAIR_SIZE * count, lambda frame: frame.rows)
        for name, offset in (
            ("contact_normal_W", 1),
            ("robot_witness_W", 4),
            ("obstacle_witness_W", 7),
        ):
            vector(name, 3 * count, lambda frame, o=offset: rows(frame)[:, o : o + 3].ravel())
        vector("capture_time_s", 1, lambda frame: [frame.capture_time_s])
        vector("unseen_time_s", count, self._unseen_time_of)
        vector("bubble_shape", 2 * count, self._bubble_shape_of)
        self.DeclareAbstractOutputPort(
            "point_cloud",
            lambda: AbstractValue.Make(empty),
            lambda context, output: output.set_value(self._published.Eval(context)),
            prerequisites_of_calc=ticket,
        )

    @property
    def num_obstacles(self) -> int:
        """N, the person parts measured."""
        return len(self._part_labels)

    @property
    def robot_geometry_ids(self) -> tuple:
        """The robot's geometries, in the order ``robot_geometry_index`` counts."""
        return self._robot_geometry_ids

    @property
    def camera(self) -> DepthCameraConfig:
        """The camera section."""
        return self._camera

    @property
    def X_WC(self) -> RigidTransform:
        """The camera's pose in world."""
        return self._X_WC

    @property
    def part_labels(self) -> tuple[tuple[int, ...], ...]:
        """Per person part its RenderLabels (ints), in the obstacles' order."""
        return self._part_labels

    def _unseen_time_of(self, frame: DepthFrame) -> np.ndarray:
        count = len(self._part_labels)
        if frame.unseen_time_s is None:
            return np.full(count, math.nan)
        return frame.unseen_time_s

    def _bubble_shape_of(self, frame: DepthFrame) -> np.ndarray:
        count = len(self._part_labels)
        if frame.bubble_shape is None or self._camera.bubble_shape != "perceived":
            return np.full(2 * count, math.nan)
        return frame.bubble_shape.ravel()

    def _empty_frame(self) -> DepthFrame:
        count = len(self._part_labels)
        rows = np.full((count, CLOSEST_PAIR_SIZE), math.nan)
        rows[:, 10] = -1.0  # no robot geometry: the projection uses the TCP
        return DepthFrame(
            capture_time_s=-math.inf,
            ranges_m=np.full(count, math.nan),
            valid=np.zeros(count),
            rows=rows.ravel(),
            points_W=np.zeros((0, 3)),
            point_parts=np.zeros(0, dtype=np.int64),
        )

    def _calc_published(self, context, value) -> None:
        frames = context.get_abstract_state(self._frames_index).get_value()
        now = context.get_time() + 1e-9
        published = frames[0]
        for frame in frames:
            if frame.capture_time_s + self._latency_s <= now:
                published = frame
        value.set_value(published)

    def _capture(self, context, state) -> EventStatus:
        import time

        start = time.perf_counter()
        depth = np.array(self._depth_port.Eval(context).data, copy=True).reshape(
            self._camera.height_px, self._camera.width_px
        )
        labels = np.array(self._label_port.Eval(context).data, copy=True).reshape(depth.shape)
        rendered = time.perf_counter()
        query = self._query_port.Eval(context)
        poses = [query.GetPoseInWorld(geometry_id) for geometry_id in self._robot_geometry_ids]
        rotations = np.array([pose.rotation().matrix() for pose in poses])
        origins = np.array([pose.translation() for pose in poses])
        seed = float(self._seed_port.Eval(context)[0])
        generator = np.random.default_rng(int(seed * 2**53) if math.isfinite(seed) else 0)
        frames = context.get_abstract_state(self._frames_index).get_value()
        frame = self._process(
            context.get_time(), depth, labels, rotations, origins, generator, frames[-1]
        )
        done = time.perf_counter()
        frame = dataclasses.replace(
            frame, render_time_s=rendered - start, process_time_s=done - rendered
        )
        self.render_times_s.append(rendered - start)
        self.process_times_s.append(done - rendered)
        # Keep the newest frame already published and every later one.
        now = context.get_time() + 1e-9
        kept = [f for f in frames if f.capture_time_s + self._latency_s > now]
        published = [f for f in frames if f.capture_time_s + self._latency_s <= now]
        if published:
            kept.insert(0, published[-1])
        kept.append(frame)
        state.get_mutable_abstract_state(self._frames_index).set_value(tuple(kept))
        return _SUCCEEDED

    def _process(self, time_s, depth, labels, rotations, origins, generator, previous):
        """One frame's measurement (pure numpy on the images)."""
        camera = self._camera
        count = len(self._part_labels)
        parts = self._lookup[labels.astype(np.int64) & 0x7FFF]
        if camera.mislabel_probability > 0.0:
            flip = generator.random(parts.shape) < camera.mislabel_probability
            surface = labels.astype(np.int64) < _RESERVED_LABEL
            parts = np.where(flip & (parts >= 0), -1, parts)
            wrong = flip & surface & (self._lookup[labels.astype(np.int64) & 0x7FFF] < 0)
            parts[wrong] = generator.integers(0, count, int(wrong.sum()))
        if camera.min_label_neighbors > 0:
            # On the rendered depth: the noise (1-3 mm here) is far below the
            # step, and it is drawn only for the pixels kept.
            step_m = camera.label_neighbor_depth_step_m
            parts = drop_isolated_labels(
                parts,
                camera.min_label_neighbors,
                None if step_m is None else depth,
                np.inf if step_m is None else step_m,
            )
        finite = np.isfinite(depth) & (depth >= camera.min_depth_m) & (depth <= camera.max_depth_m)
        rows_px, cols_px = np.nonzero((parts >= 0) & finite)
        z = depth[rows_px, cols_px].astype(float)
        keep = np.ones(z.size, dtype=bool)
        if camera.dropout_probability > 0.0:
            keep = generator.random(z.size) >= camera.dropout_probability
        z = z + camera.depth_sigma_m(z) * generator.standard_normal(z.size)
        keep &= z > 0.0
        rows_px, cols_px, z = rows_px[keep], cols_px[keep], z[keep]
        point_parts = parts[rows_px, cols_px]
        if self._converter is not None:
            points_W = self._converter.points_W(rows_px, cols_px, z)
        else:
            points_C = deproject(rows_px, cols_px, z, self._focal, self._center)
            points_W = points_C @ self._R_WC.T + self._p_WC
        if camera.self_filter_margin_m is not None and points_W.shape[0]:
            clear = (
                min_distance_to_capsules(
                    points_W, rotations, origins, self._half_lengths, self._radii
                )
                >= camera.self_filter_margin_m
            )
            points_W, point_parts = points_W[clear], point_parts[clear]
        ranges = np.full(count, math.nan)
        valid = np.zeros(count)
        rows = previous.rows.reshape(count, CLOSEST_PAIR_SIZE).copy()
        memory = (
            np.full((count, SHAPE_MEMORY_SIZE), math.nan)
            if previous.shape_memory is None
            else previous.shape_memory.copy()
        )
        bubble_shape = np.full((count, 2), math.nan)
        capsules = np.full((count, 8), math.nan)
        seen_points = list(previous.seen_points or (None,) * count)
        seen_time_s = (
            np.full(count, math.nan)
            if previous.seen_time_s is None
            else previous.seen_time_s.copy()
        )
        correction_m = (
            np.zeros(count)
            if previous.capsule_correction_m is None
            else previous.capsule_correction_m.copy()
        )
        unseen_time_s = time_s - seen_time_s
        for index in range(count):
            points = points_W[point_parts == index]
            if points.shape[0] < camera.min_points:
                inferred = self._inferred_row(
                    seen_points[index],
                    unseen_time_s[index],
                    correction_m[index],
                    rotations,
                    origins,
                )
                if inferred is not None:
                    ranges[index], rows[index] = inferred[0], inferred
                    valid[index] = 1.0
                continue
            if points.shape[0] > camera.max_points_per_part:
                stride = math.ceil(points.shape[0] / camera.max_points_per_part)
                points = points[::stride]
            gap, capsule, point, surface_G, surface_W, direction = closest_to_capsules(
                points, rotations, origins, self._half_lengths, self._radii
            )
            row = [gap, *direction, *surface_W, *points[point], float(capsule), *surface_G]
            points_gap_m = gap
            memory[index] = self._remember(memory[index], points)
            if camera.range_model == "capsule":
                placed = place_remembered_capsule(
                    points,
                    memory[index],
                    self._p_WC,
                    rotations,
                    origins,
                    self._half_lengths,
                    self._radii,
                )
                if placed is not None:
                    fitted_gap, fitted_capsule, fitted_G, fitted_W, fitted_u, person_W, pose = (
                        placed
                    )
                    capsules[index] = [*pose[0], *memory[index, :3], pose[1], memory[index, 3]]
                    # The lesser of the two ranges: the safe side.
                    if fitted_gap < gap:
                        gap, direction = fitted_gap, fitted_u
                        row = [gap, *fitted_u, *fitted_W, *person_W, float(fitted_capsule)]
                        row += list(fitted_G)
            if np.all(np.isfinite(memory[index])):
                bubble_shape[index] = (
                    1.0 / memory[index, 3],
                    meeting_angle_rad(memory[index, :3], direction),
                )
            ranges[index] = gap
            valid[index] = 1.0
            rows[index] = row
            stride = max(1, math.ceil(points.shape[0] / SEEN_POINTS_KEPT))
            seen_points[index] = points[::stride].copy()
            seen_time_s[index] = time_s
            correction_m[index] = min(gap - points_gap_m, 0.0)
        return DepthFrame(
            capture_time_s=time_s,
            ranges_m=ranges,
            valid=valid,
            rows=rows.ravel(),
            points_W=points_W,
            point_parts=point_parts,
            shape_memory=memory,
            bubble_shape=bubble_shape,
            capsules=capsules,
            seen_points=tuple(seen_points),
            seen_time_s=seen_time_s,
            capsule_correction_m=correction_m,
        )

    def _inferred_row(self, points, unseen_s, correction_m, rotations, origins):
        """The closest-pair row of a part seen before and not now, or None.

        Its last points, from the robot's pose of this frame: the range less
        ``unseen_human_speed_m_per_s`` times the time unseen (and the placed
        capsule's correction of that frame), but not below 0 once the
        points' own range is above it: the part may have come closer at up
        to that speed, and 0 is the fail-safe's "possibly adjacent".
        """
        speed = self._camera.unseen_human_speed_m_per_s
        if speed is None or points is None or not math.isfinite(unseen_s):
            return None
        gap, capsule, point, surface_G, surface_W, direction = closest_to_capsules(
            points, rotations, origins, self._half_lengths, self._radii
        )
        inferred_m = max(gap + correction_m - speed * unseen_s, min(gap, 0.0))
        return np.array(
            [inferred_m, *direction, *surface_W, *points[point], float(capsule), *surface_G]
        )

    def _remember(self, memory, points):
        """The part's shape memory after this frame (``depth_geometry.update_shape_memory``)."""
        if points.shape[0] < self._camera.fit_min_points:
            return memory
        fit = fit_capsule(points, self._p_WC)
        if fit is None:
            return memory
        # One pixel's footprint at the part's depth z_C (m).
        depth_m = float(np.mean((points - self._p_WC) @ self._R_WC[:, 2]))
        pixel_m = 2.0 * depth_m * math.tan(0.5 * self._camera.fov_y_rad) / self._camera.height_px
        return update_shape_memory(memory, fit, pixel_m)


class DrakeDeprojection:
    """The person's pixels to world points with Drake's ``DepthImageToPointCloud``.

    The converter (C++) runs on its own Context: the frame's noisy depths at
    the person's pixels (NaN elsewhere: no point) and X_WC are fixed on its
    inputs, and the person's points are taken from the world cloud it
    returns (row-major, one point per pixel; float32, as Drake's
    PointCloud stores them).
    """

    def __init__(self, info, X_WC):
        from pydrake.perception import DepthImageToPointCloud
        from pydrake.systems.sensors import ImageDepth32F

        self._converter = DepthImageToPointCloud(info)
        self._context = self._converter.CreateDefaultContext()
        self._converter.camera_pose_input_port().FixValue(self._context, X_WC)
        self._image = ImageDepth32F(info.width(), info.height())
        self._width = info.width()
        # A view of the image's own pixels (H, W): written in place.
        self._depth = self._image.mutable_data[:, :, 0]
        self._port = self._converter.depth_image_input_port()
        self._output = self._converter.point_cloud_output_port()

    def points_W(self, rows_px, cols_px, depth_m) -> np.ndarray:
        """World points (M, 3) (m) of pixels (rows, cols) at depths z_C (m)."""
        self._depth.fill(np.nan)
        self._depth[rows_px, cols_px] = depth_m
        self._port.FixValue(self._context, self._image)
        cloud = self._output.Eval(self._context)
        return cloud.xyzs()[:, rows_px * self._width + cols_px].T.astype(float)


def _producer(empty, calc):
    from pydrake.systems.framework import ValueProducer

    return ValueProducer(allocate=lambda: AbstractValue.Make(empty), calc=calc)


def part_render_labels(scene) -> tuple[tuple[int, ...], ...]:
    """Per obstacle of a scene, the RenderLabels of its body's visual geometry.

    MultibodyPlant labels each visual geometry with its body's index; the
    label image then tells the person's parts apart.

    Raises:
        ValueError: if a part has no rendered (perception) geometry.
    """
    inspector = scene.scene_graph.model_inspector()
    labels = []
    for obstacle in scene.obstacles:
        found = []
        for geometry_id in scene.plant.GetVisualGeometriesForBody(obstacle.body):
            properties = inspector.GetPerceptionProperties(geometry_id)
            if properties is not None and properties.HasProperty("label", "id"):
                found.append(int(properties.GetProperty("label", "id")))
        if not found:
            raise ValueError(
                f"sensor.kind = 'depth_camera' is not allowed: the person part "
                f"{obstacle.name!r} has no visual geometry with a perception role (a label)"
            )
        labels.append(tuple(sorted(set(found))))
    return tuple(labels)


def add_depth_camera(builder: DiagramBuilder, scene_graph, camera: DepthCameraConfig):
    """Adds the renderer (once) and Drake's RgbdSensor at the camera's pose.

    Returns:
        The RgbdSensor (its query input connected).
    """
    if not scene_graph.HasRenderer(RENDERER_NAME):
        scene_graph.AddRenderer(RENDERER_NAME, MakeRenderEngineVtk(RenderEngineVtkParams()))
    core = RenderCameraCore(
        RENDERER_NAME,
        camera_info(camera),
        ClippingRange(0.5 * camera.min_depth_m, 1.01 * camera.max_depth_m),
        RigidTransform(),
    )
    depth_camera = DepthRenderCamera(core, DepthRange(camera.min_depth_m, camera.max_depth_m))
    rgbd = builder.AddNamedSystem(
        "depth_camera",
        RgbdSensor(
            parent_id=scene_graph.world_frame_id(),
            X_PB=camera_pose(camera),
            depth_camera=depth_camera,
            show_window=False,
        ),
    )
    builder.Connect(scene_graph.get_query_output_port(), rgbd.query_object_input_port())
    return rgbd


def add_depth_range_sensor(
    builder: DiagramBuilder, scene, stack, *, name: str = "range_sensor"
) -> DepthRangeSensor:
    """Adds the camera and the DepthRangeSensor for a scene with a plant.

    Args:
        builder: the builder holding ``scene`` (``scene_graph``, ``plant``,
            ``robot_geometry_ids``, ``obstacles`` with ``body`` and ``name``).
        scene: the scene.
        stack: a ``StackConfig`` with ``sensor.kind`` "depth_camera": its
            ``sensor.camera``; T_s = ``estimator.sample_period_s`` is the
            frame period, captured one control tick before the estimator
            samples.

    Returns:
        The sensor (the stack's ``range_sensor``).
    """
    camera = stack.sensor.camera
    period_s = stack.estimator.sample_period_s
    rgbd = add_depth_camera(builder, scene.scene_graph, camera)
    half_lengths, radii = capsule_parameters(
        scene.scene_graph.model_inspector(), scene.robot_geometry_ids
    )
    sensor = builder.AddNamedSystem(
        name,
        DepthRangeSensor(
            camera,
            camera_pose(camera),
            scene.robot_geometry_ids,
            half_lengths,
            radii,
            part_render_labels(scene),
            period_s,
            capture_lead_s=min(stack.robot.control_period_s, 0.5 * period_s),
        ),
    )
    seed = builder.AddNamedSystem(
        f"{name}_seed", RandomSource(RandomDistribution.kUniform, 1, period_s)
    )
    builder.Connect(
        scene.scene_graph.get_query_output_port(), sensor.GetInputPort("geometry_query")
    )
    builder.Connect(rgbd.depth_image_32F_output_port(), sensor.GetInputPort("depth_image"))
    builder.Connect(rgbd.label_image_output_port(), sensor.GetInputPort("label_image"))
    builder.Connect(seed.get_output_port(), sensor.GetInputPort("seed_uniform"))
    return sensor
