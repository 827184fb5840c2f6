"""The ``sensor.camera`` section: a simulated depth camera (no Drake import).

Read by ``msea_drake.systems.depth_range_sensor`` when ``sensor.kind`` is
``depth_camera`` (``msea_drake.stack_config.SensorConfig``). The camera's
frame period is the estimator's T_s (``estimator.sample_period_s``), as for
the geometry sensor: T_s follows the camera.

Depth noise (per pixel, along the optical axis, Gaussian):

    sigma_z(z) = a + b (z - z_0)^2

the axial noise model of a structured-light sensor measured by Nguyen,
Izadi and Lovell, "Modeling Kinect Sensor Noise for Improved 3D
Reconstruction and Tracking", 3DIMPVT 2012, eq. (5) (a = 1.2 mm,
b = 1.9 mm/m^2, z_0 = 0.4 m, for surfaces within 60 deg of facing the
camera): sigma grows with the depth squared, as the disparity error of any
triangulating (structured-light or stereo) sensor does.
"""

import dataclasses

from msea_drake.core.validation import (
    require_choice,
    require_in_range,
    require_int_at_least,
    require_vector,
)

#: ``sensor.camera.range_model``: to the nearest point, or also to the fitted capsule.
RANGE_MODELS = ("points", "capsule")
#: How the person's pixels become world points (``DepthCameraConfig.deprojection``).
DEPROJECTIONS = ("numpy", "drake")
#: ``sensor.camera.bubble_shape``: the bubble's shape inputs from the points or the scenario.
BUBBLE_SHAPE_SOURCES = ("perceived", "scenario")


@dataclasses.dataclass(frozen=True)
class DepthCameraConfig:
    """A depth camera looking at the cell, mounted in world.

    Attributes:
        width_px: image width (pixels), in [16, 1920].
        height_px: image height (pixels), in [16, 1080].
        fov_y_rad: vertical field of view (rad), in [0.1, 3.0].
        position_m: the camera's optical centre in world (m); None (the
            default): placed from the scene's geometry, looking across the
            line from the robot's sweep to the person's hand from 45 deg up,
            at ``target_m`` (``msea_drake.core.camera_placement``; the arm
            scenario places it, docs/perception.md).
        target_m: a world point (m) on the optical axis (+z of the camera
            frame, which looks along +z, x right, y down); at least 1 cm
            from ``position_m``; None (the default): the centre of the
            workspace, as the scene gives it.
        min_depth_m: nearest measurable depth (m), in [0.01, 10).
        max_depth_m: farthest measurable depth (m), in (min_depth_m, 20].
        noise_sigma_m: a of sigma_z(z) (m), in [0, 0.1].
        noise_quadratic_per_m: b of sigma_z(z) (1/m), in [0, 1].
        noise_reference_depth_m: z_0 of sigma_z(z) (m), in [0, 10].
        dropout_probability: per pixel, the probability that its depth is
            lost (no return), in [0, 1).
        latency_s: a frame captured at t_c reaches the stack at t_c +
            latency_s (s), in [0, 1].
        mislabel_probability: per pixel, the probability that the
            segmentation (the label image, a stand-in for a person-
            segmentation network) is wrong, in [0, 1): a person pixel is
            dropped, a robot or table pixel is labelled as a random person
            part.
        self_filter_margin_m: None: trust the labels. A margin (m) in
            [0, 0.1]: also drop every point within this distance of the
            robot's collision geometry (its own pose from forward
            kinematics); gaps below the margin then read as the margin or
            more (docs/perception.md).
        min_points: fewest points of a part for a valid range (fewer:
            occluded or out of view, ``valid`` = 0), >= 1.
        max_points_per_part: at most this many points per part and frame
            (a regular subsample beyond), >= 1.
        range_model: "capsule" (default): the range is the lesser of the
            nearest visible point's and the part's capsule's, fitted to its
            points and remembered across frames
            (``depth_geometry.place_remembered_capsule``), so the side or the
            end the robot hides counts as occupied (unseen is not free;
            docs/perception.md). "points": to the nearest visible point only
            (the hidden side reads as free: on arm.yaml with the overhead
            default camera MSEA then peaked at 2.0 x IC's).
        fit_min_points: fewest points of a part for a shape fit (its
            capsule, the bubble's shape and meeting angle), >= 3.
        min_label_neighbors: drop a person pixel unless at least this many
            of its 8 neighbours carry the same part (``depth_segmentation``:
            a stray label is an isolated pixel, a part a region), in [0, 8];
            0 (the default) keeps every labelled pixel. For a segmentation
            that errs pixel by pixel (``mislabel_probability`` > 0); 3 keeps
            a part's silhouette edges (docs/perception.md).
        label_neighbor_depth_step_m: with ``min_label_neighbors`` > 0, a
            neighbour counts only if its depth is within this step (m) of
            the pixel's, in (0, 1], or None: any depth. A limb's surface
            changes by at most sqrt(2 r w) between neighbours (w one
            pixel's footprint; 1.8 cm for r = 4 cm, w = 4 mm, at the
            silhouette), so 0.03 keeps it and drops a label on the robot or
            the table beside it.
        deprojection: "numpy": only the person's pixels (after the noise)
            are deprojected, in numpy (the pinhole model of
            ``depth_geometry.deproject``). "drake": Drake's C++
            ``DepthImageToPointCloud`` converts the whole noisy depth image
            to a world point cloud, of which the person's pixels are taken.
            The same points to float32 rounding (``tests/test_depth_camera.py``);
            docs/perception.md has what each costs.
        unseen_human_speed_m_per_s: a part seen before and not now (occluded,
            out of view) keeps its last points, and its range is their
            distance from the robot's current pose less this speed (m/s)
            times the time unseen, never below 0 (unseen is not free:
            the part may have come closer at up to this speed). In [0.1, 5];
            default 2.0, ISO 13855's approach speed of a hand or arm within
            0.5 m (1.6 m/s is its walking speed). None: an unseen part is
            invalid, and after ``estimator.max_sample_age_s`` the estimator
            reads it as adjacent (its fail-safe 0 m).
        bubble_shape: "perceived": the StageFsm's bubble (eq. 10) takes the
            curvature C_r = 1 / r and the meeting angle phi of each part from
            its fitted shape (the scenario's where the part is not seen or
            not yet fitted). "scenario": the scenario's values always.
    """

    width_px: int = 320
    height_px: int = 240
    fov_y_rad: float = 0.9
    position_m: tuple[float, float, float] | None = None
    target_m: tuple[float, float, float] | None = None
    min_depth_m: float = 0.1
    max_depth_m: float = 4.0
    noise_sigma_m: float = 0.0012
    noise_quadratic_per_m: float = 0.0019
    noise_reference_depth_m: float = 0.4
    dropout_probability: float = 0.0
    latency_s: float = 0.0
    mislabel_probability: float = 0.0
    self_filter_margin_m: float | None = None
    min_points: int = 5
    max_points_per_part: int = 4000
    range_model: str = "capsule"
    fit_min_points: int = 30
    bubble_shape: str = "perceived"
    unseen_human_speed_m_per_s: float | None = 2.0
    min_label_neighbors: int = 0
    label_neighbor_depth_step_m: float | None = None
    deprojection: str = "numpy"

    def __post_init__(self) -> None:
        prefix = "sensor.camera."
        object.__setattr__(
            self, "width_px", require_int_at_least(prefix + "width_px", self.width_px, 16)
        )
        object.__setattr__(
            self, "height_px", require_int_at_least(prefix + "height_px", self.height_px, 16)
        )
        require_in_range(prefix + "width_px", self.width_px, 16, 1920)
        require_in_range(prefix + "height_px", self.height_px, 16, 1080)
        require_in_range(prefix + "fov_y_rad", self.fov_y_rad, 0.1, 3.0)
        self._check_pose(prefix)
        require_in_range(prefix + "min_depth_m", self.min_depth_m, 0.01, 10.0, high_inclusive=False)
        require_in_range(
            prefix + "max_depth_m", self.max_depth_m, self.min_depth_m, 20.0, low_inclusive=False
        )
        require_in_range(prefix + "noise_sigma_m", self.noise_sigma_m, 0.0, 0.1)
        require_in_range(prefix + "noise_quadratic_per_m", self.noise_quadratic_per_m, 0.0, 1.0)
        require_in_range(
            prefix + "noise_reference_depth_m", self.noise_reference_depth_m, 0.0, 10.0
        )
        require_in_range(
            prefix + "dropout_probability",
            self.dropout_probability,
            0.0,
            1.0,
            high_inclusive=False,
        )
        require_in_range(prefix + "latency_s", self.latency_s, 0.0, 1.0)
        require_in_range(
            prefix + "mislabel_probability",
            self.mislabel_probability,
            0.0,
            1.0,
            high_inclusive=False,
        )
        if self.self_filter_margin_m is not None:
            require_in_range(prefix + "self_filter_margin_m", self.self_filter_margin_m, 0.0, 0.1)
        object.__setattr__(
            self, "min_points", require_int_at_least(prefix + "min_points", self.min_points, 1)
        )
        object.__setattr__(
            self,
            "max_points_per_part",
            require_int_at_least(prefix + "max_points_per_part", self.max_points_per_part, 1),
        )
        require_choice(prefix + "range_model", self.range_model, RANGE_MODELS)
        object.__setattr__(
            self,
            "fit_min_points",
            require_int_at_least(prefix + "fit_min_points", self.fit_min_points, 3),
        )
        require_choice(prefix + "bubble_shape", self.bubble_shape, BUBBLE_SHAPE_SOURCES)
        if self.unseen_human_speed_m_per_s is not None:
            require_in_range(
                prefix + "unseen_human_speed_m_per_s", self.unseen_human_speed_m_per_s, 0.1, 5.0
            )
        require_choice(prefix + "deprojection", self.deprojection, DEPROJECTIONS)
        object.__setattr__(
            self,
            "min_label_neighbors",
            require_int_at_least(prefix + "min_label_neighbors", self.min_label_neighbors, 0),
        )
        require_in_range(prefix + "min_label_neighbors", self.min_label_neighbors, 0, 8)
        if self.label_neighbor_depth_step_m is not None:
            require_in_range(
                prefix + "label_neighbor_depth_step_m",
                self.label_neighbor_depth_step_m,
                0.0,
                1.0,
                low_inclusive=False,
            )

    @property
    def is_placed(self) -> bool:
        """True when the pose is given (False: the scene places the camera or aims it)."""
        return self.position_m is not None and self.target_m is not None

    def _check_pose(self, prefix: str) -> None:
        if self.position_m is not None:
            position = require_vector(prefix + "position_m", self.position_m, 3)
            object.__setattr__(self, "position_m", position)
        if self.target_m is not None:
            target = require_vector(prefix + "target_m", self.target_m, 3)
            object.__setattr__(self, "target_m", target)
        if self.position_m is None or self.target_m is None:
            return
        gap_m = (
            sum((a - b) ** 2 for a, b in zip(self.position_m, self.target_m, strict=True)) ** 0.5
        )
        if gap_m < 0.01:
            raise ValueError(
                f"{prefix}target_m = {self.target_m!r} is not allowed: it must lie at least "
                f"0.01 m from {prefix}position_m = {self.position_m!r} (it sets the optical axis)"
            )

    def depth_sigma_m(self, depth_m):
        """sigma_z(z) (m) of the module's noise model, for z (m, float or array)."""
        offset = depth_m - self.noise_reference_depth_m
        return self.noise_sigma_m + self.noise_quadratic_per_m * offset * offset
