"""The arm scene in Meshcat: geometry, contact forces, bubbles, legend and camera.

:func:`add_arm_visualization` is what ``build_arm_diagram(..., meshcat=m)``
adds (so ``msea-drake view arm`` and the recorded ``replay.html`` show the
same scene):

- Drake's ``MeshcatVisualizer`` (illustration geometry under
  ``/drake/visualizer``: the robot, the table, the person's skin-coloured
  parts ``human_<name>``);
- Drake's ``ContactVisualizer`` (``/drake/contact_forces``): one arrow per
  contact, force and moment, in the colours of :data:`CONTACT_FORCE_RGBA`
  and :data:`CONTACT_MOMENT_RGBA`, 1 m per :data:`NEWTONS_PER_M` N;
- the :class:`~msea_drake.systems.arm_bubble_visualizer.ArmBubbleVisualizer`
  (``/msea/arm``): the critical obstacle's bubbles along u in stage colours
  and a legend facing the camera;
- with ``sensor.kind: depth_camera``, the
  :class:`~msea_drake.perception.cloud_visualizer.PointCloudVisualizer`
  (``/msea/camera``, the system ``camera_cloud``): the depth camera's person
  points coloured by part and its frustum (a second view of what the stack
  perceives);
- a camera that frames the robot and the person (:func:`frame_view`);
  the replay turns it onto the first contact once its run is recorded
  (:func:`frame_first_contact`).

The framing is computed from the scene, not from numbers for one robot: the
points that must be in view (:func:`view_points_m`) are the robot's base and
its bodies at q(0), the corners of the TCP reference's sweep and every part
of the person at both ends of the hand path, padded by the part's size. The
camera looks down from :data:`CAMERA_ELEVATION_DEG` above the horizontal,
from the azimuth (every :data:`AZIMUTH_STEP_DEG`) at which the fewest of the
person's and the robot's points are hidden behind the robot's links,
its sweep or the person's parts
(:func:`occlusion`); among equally good ones, the most side-on to the
line from the robot to the person (the gap between them is seen across),
with the person on the right if that still ties. The distance is the
smallest at which every point and the legend fit a 4:3 view (a wider window
shows more at the sides).
SetCamera and SetCameraPose are part of the Meshcat's static scene, so a
``StaticHtml()`` replay opens with the same view.

The replay (``msea_drake.scenes.arm.replay``) knows more once its run is
recorded: where and when the robot first touched the person. It then frames
that contact (:func:`frame_first_contact`) from the geometry alone, for any
arm: the first tick with contact force, the closest robot/person points and
the normal n (robot to person) there (:func:`first_contact`), and the TCP.
The ideal line of sight f is perpendicular to n (the gap between robot and
person seen edge-on) and, as far as that allows, to the arm's base-to-TCP
direction a and to the touched part's long axis p (the arm and the part seen
broadside, not end-on): the least f^T M f with M = n n^T + (a a^T + p p^T) / 2
(:func:`contact_cost_matrix`; without p it is +-(n x a)). The camera stays
between :data:`CONTACT_MIN_ELEVATION_DEG` and :data:`CONTACT_MAX_ELEVATION_DEG`
above the horizontal (above the table, and not top-down: Meshcat's orbit
camera keeps z up). Among the two ideal directions (+- M's least
eigenvector) and a grid of azimuths and elevations, the camera is the one
whose lines of sight to the contact point and to the TCP pass through none
of the robot's, the person's and the table's oriented bounding boxes at that
instant (:func:`blocked`; a box that holds the point itself does not hide
it: the touching link, the fingers around the TCP), then the one of least
cost, pulled slightly toward the scene's view (:data:`SCENE_VIEW_WEIGHT`;
:func:`contact_framing`). Its distance fits the points of the scene's
framing above, a box of :data:`CONTACT_MARGIN_M` about the contact point and
about the TCP, the touched part's boxes and the legend: the robot and the
person stay in view. The simulation is the same run either way: only the
viewer's camera and the legend's place change, after the run.
"""

import dataclasses
import math
from typing import NamedTuple

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Rgba, Role
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams

from msea_drake.humans.parts import part_centre_m
from msea_drake.humans.scene import HumanPathGeometry, part_axis
from msea_drake.systems.arm_bubble_visualizer import (
    ArmBubbleVisualizer,
    arm_legend_png,
    arm_legend_rows,
)
from msea_drake.systems.meshcat_text import image_plane, png_size_px

#: Publish period of every visualizer (s): 32 frames per simulated second.
PUBLISH_PERIOD_S = 1.0 / 32.0
#: Contact arrows: 1 m per 100 N, so MSEA's ~20 N peak on the Panda is a
#: 0.2 m arrow and IC's ~70 N 0.7 m (at 200 N/m MSEA's was 1 cm beyond the
#: capsules it starts between).
NEWTONS_PER_M = 100.0
NEWTON_METERS_PER_M = 3.0
#: Arrow shaft radius (m): Drake's default 2 mm is a hairline at the framing.
CONTACT_ARROW_RADIUS_M = 0.004
#: The slider's near-black force arrow; point and hydroelastic contacts alike
#: (Drake's defaults, green and red, read as the Stage I and III bubbles).
CONTACT_FORCE_RGBA = (0.05, 0.05, 0.05, 1.0)
CONTACT_MOMENT_RGBA = (0.55, 0.15, 0.75, 1.0)
#: Vertical field of view (deg): less perspective distortion than Meshcat's 75.
CAMERA_FOV_DEG = 40.0
#: How far above the horizontal the camera looks down (deg): over the table's
#: edge onto the sweep, so the person's hand is not hidden behind the table.
CAMERA_ELEVATION_DEG = 28.0
#: The aspect ratio (width / height) the framing is computed for.
FRAME_ASPECT = 4.0 / 3.0
#: Each point stays inside this fraction of the half field of view.
FRAME_FILL = 0.92
#: Padding (m) about each robot body origin: about a link's radius.
ROBOT_LINK_PADDING_M = 0.07
#: The azimuths tried (deg apart), and hidden fractions closer than this
#: count as equal (one point in 50).
AZIMUTH_STEP_DEG = 15.0
HIDDEN_TIE = 0.02
#: The path phases at which the person's points are sampled (0: retracted,
#: 1: extended) and the samples per capsule axis.
PERSON_PHASES = (0.0, 0.5, 1.0)
SAMPLES_PER_AXIS = 3
#: Legend width as a fraction of the view's width at the target (before the
#: legend is added), and the gap (m) between the scene's top and the legend.
LEGEND_WIDTH_FRACTION = 0.7
LEGEND_GAP_M = 0.04
#: The name of the depth camera's point-cloud visualizer in the diagram.
CLOUD_SYSTEM_NAME = "camera_cloud"
#: The name of the bubbles' (and the legend's) visualizer in the diagram.
BUBBLES_SYSTEM_NAME = "arm_bubbles"
#: The replay's contact view stays this far above the horizontal (deg): above
#: the table top, and short of top-down (Meshcat's orbit camera keeps z up).
CONTACT_MIN_ELEVATION_DEG = 10.0
CONTACT_MAX_ELEVATION_DEG = 60.0
#: The contact view's candidate directions besides the two ideal ones: every
#: this many degrees of azimuth and of elevation.
CONTACT_AZIMUTH_STEP_DEG = 10.0
CONTACT_ELEVATION_STEP_DEG = 10.0
#: Among unhidden contact views, the cost f^T M f (:func:`contact_cost_matrix`,
#: f the view direction) plus this weight times (1 - f . f_scene) / 2: a
#: slight pull toward the scene's own view when two are nearly as good.
SCENE_VIEW_WEIGHT = 0.1
#: A box is elongated (has a long axis) when its longest half width is at
#: least this many times the next one.
ELONGATED_RATIO = 1.5
#: Margin (m) kept in view about the contact point and about the TCP.
CONTACT_MARGIN_M = 0.1
#: A box holds a point (and does not hide it) within this tolerance (m):
#: the contact point lies on the touching capsule's surface, the midpoint of
#: two witness points a fraction of a millimetre deep.
BOX_HOLDS_TOLERANCE_M = 2e-3


def _box_corners(low, high) -> np.ndarray:
    """The 8 corners (8, 3) of the axis-aligned box [low, high]."""
    low, high = np.asarray(low, float), np.asarray(high, float)
    return np.array(
        [
            [(low, high)[i][0], (low, high)[j][1], (low, high)[k][2]]
            for i in (0, 1)
            for j in (0, 1)
            for k in (0, 1)
        ]
    )


def robot_points_m(plant, robot_model) -> np.ndarray:
    """The robot's body origins at the plant's default state (q(0)), (N, 3) (m)."""
    context = plant.CreateDefaultContext()
    return np.array(
        [
            plant.EvalBodyPoseInWorld(context, plant.get_body(index)).translation()
            for index in plant.GetBodyIndices(robot_model)
        ]
    )


def person_points_m(config) -> np.ndarray:
    """Corners (m) of every part's box at both ends of the hand path, (8 P, 3).

    Args:
        config: the ``ArmSceneConfig`` (its ``parts`` and ``human_path``).
    """
    path = config.scene.human_path
    extended = path.hand_extended_position_m
    corners = []
    for part in config.scene.parts:
        pad = part.bounding_radius_m()
        for hand in (path.hand_retracted_position_m, extended):
            centre = np.array(part_centre_m(part, hand, extended))
            corners.append(_box_corners(centre - pad, centre + pad))
    return np.concatenate(corners)


def person_samples_m(config) -> tuple[np.ndarray, np.ndarray]:
    """Points (m) on every part's axis at the :data:`PERSON_PHASES`, and radii.

    A capsule's axis from end to end, a sphere's or a box's centre; each
    with the part's radius (a box's half smallest edge) when it stands for
    the part as an occluder in :func:`hidden`.

    Returns:
        (points (K, 3) in m, radii (K,) in m).
    """
    path = config.scene.human_path
    geometry = HumanPathGeometry.of(path)
    retracted = np.array(path.hand_retracted_position_m)
    extended = np.array(path.hand_extended_position_m)
    points, radii = [], []
    for phase in PERSON_PHASES:
        hand = retracted + phase * (extended - retracted)
        for part in config.scene.parts:
            centre = np.array(part_centre_m(part, hand, extended))
            half = 0.5 * part.length_m if part.shape == "capsule" else 0.0
            radius = 0.5 * min(part.box_size_m) if part.shape == "box" else part.radius_m
            axis = part_axis(part, geometry)
            for t in np.linspace(-1.0, 1.0, SAMPLES_PER_AXIS):
                points.append(centre + t * half * axis)
                radii.append(radius)
    return np.array(points), np.array(radii)


def robot_occluders_m(links_m: np.ndarray, sweep_m: np.ndarray) -> np.ndarray:
    """Sphere centres (m) that stand for the robot: links and the TCP's sweep.

    The body origins at q(0), points halfway between consecutive ones (the
    links between the joints) and the sweep's corners and centre (where the
    hand is while it moves); each a sphere of ROBOT_LINK_PADDING_M.
    """
    halfway = 0.5 * (links_m[1:] + links_m[:-1])
    return np.vstack([links_m, halfway, sweep_m, np.mean(sweep_m, axis=0)])


def hidden(camera_m, points_m: np.ndarray, centres_m: np.ndarray, radii_m) -> np.ndarray:
    """Which points' lines of sight from the camera pass through a sphere first.

    Args:
        camera_m: the camera (m).
        points_m: (K, 3) the points looked at (m).
        centres_m: (S, 3) the spheres' centres (m).
        radii_m: (S,) their radii (m).

    Returns:
        (K,) booleans. A sphere the point lies in (its own part, a hand
        touching the gripper) does not hide it: only a sphere wholly in front
        of it does.
    """
    ray = points_m - camera_m
    length = np.linalg.norm(ray, axis=1)
    direction = ray / length[:, None]
    to_centre = centres_m - camera_m  # (S, 3)
    along = direction @ to_centre.T  # (K, S)
    offset = to_centre[None, :, :] - along[..., None] * direction[:, None, :]
    miss = np.linalg.norm(offset, axis=2)
    radii = np.broadcast_to(np.asarray(radii_m, float), (len(centres_m),))
    blocked = (miss < radii) & (along > 0.0) & (along < length[:, None] - radii)
    return blocked.any(axis=1)


def occlusion(camera_m, robot_m, person_m, person_radii_m) -> float:
    """How much of the person and the robot a camera misses (0 best, 2 worst).

    The fraction of the person's points hidden by the robot or by the
    person's other parts, plus the fraction of the robot's points hidden by
    the person or by its own links (seen end-on, a folded arm is a blob).
    """
    pad = np.full(len(robot_m), ROBOT_LINK_PADDING_M)
    centres = np.vstack([robot_m, person_m])
    radii = np.concatenate([pad, person_radii_m])
    person = hidden(camera_m, person_m, centres, radii)
    robot = hidden(camera_m, robot_m, centres, radii)
    return float(np.mean(person) + np.mean(robot))


def sweep_points_m(reference) -> np.ndarray:
    """The 8 corners (m) of the box that holds the TCP reference c +- |a|."""
    centre = np.array(reference.center_m)
    amplitude = np.abs(np.array(reference.amplitude_m))
    return _box_corners(centre - amplitude, centre + amplitude)


def view_points_m(scenario, config, plant, robot_model) -> tuple[np.ndarray, np.ndarray]:
    """(robot side, person) points (m) that must be in view (module doc)."""
    base = np.array(scenario.robot.base_position_m)
    links = robot_points_m(plant, robot_model)
    padded = np.concatenate(
        [_box_corners(p - ROBOT_LINK_PADDING_M, p + ROBOT_LINK_PADDING_M) for p in links]
    )
    robot = np.vstack([base, padded, sweep_points_m(scenario.reference)])
    return robot, person_points_m(config)


@dataclasses.dataclass(frozen=True)
class CameraView:
    """A perspective camera pose (world, m) and its orthonormal basis.

    Attributes:
        position_m: the camera C.
        target_m: the point T it looks at (the orbit centre).
        right, up, forward: the view's unit axes (forward = (T - C) / |T - C|).
        fov_deg: vertical field of view (deg).
    """

    position_m: np.ndarray
    target_m: np.ndarray
    right: np.ndarray
    up: np.ndarray
    forward: np.ndarray
    fov_deg: float

    @property
    def distance_m(self) -> float:
        """|T - C| (m)."""
        return float(np.linalg.norm(self.target_m - self.position_m))


def view_basis(azimuth_rad: float, elevation_deg: float):
    """(right, up, forward) of a camera looking along the horizontal azimuth
    (rad, from world x toward y), tilted down by ``elevation_deg``."""
    elevation = math.radians(elevation_deg)
    horizontal = np.array([math.cos(azimuth_rad), math.sin(azimuth_rad), 0.0])
    forward = math.cos(elevation) * horizontal - math.sin(elevation) * np.array([0.0, 0.0, 1.0])
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return right, up, forward


def choose_basis(points_m, robot_m, person_m, occluders_m, samples, elevation_deg: float):
    """The view's (right, up, forward) by the rule of the module doc.

    Args:
        points_m: everything that must be in view (m).
        robot_m, person_m: the robot's and the person's points (m).
        occluders_m: sphere centres for the robot (:func:`robot_occluders_m`).
        samples: the person's points and radii (:func:`person_samples_m`).
        elevation_deg: the camera's downward tilt (deg).
    """
    d = np.mean(person_m, axis=0) - np.mean(robot_m, axis=0)
    d[2] = 0.0
    d = d / np.linalg.norm(d) if np.linalg.norm(d) > 1e-6 else np.array([1.0, 0.0, 0.0])
    best = None
    for azimuth_deg in np.arange(0.0, 360.0, AZIMUTH_STEP_DEG):
        basis = view_basis(math.radians(azimuth_deg), elevation_deg)
        right, _, forward = basis
        camera = fit_view(points_m, *basis, CAMERA_FOV_DEG).position_m
        missed = occlusion(camera, occluders_m, *samples)
        horizontal = forward[:2] / np.linalg.norm(forward[:2])
        side_on = 1.0 - abs(float(horizontal @ d[:2]))
        key = (-round(missed / HIDDEN_TIE), round(side_on, 3), float(right @ d) > 0.0)
        if best is None or key > best[0]:
            best = (key, basis)
    return best[1]


def fit_view(points_m: np.ndarray, right, up, forward, fov_deg: float) -> CameraView:
    """The closest camera along -forward that shows every point (4:3 view).

    The target is the centre of the points' extent across the view; the
    distance D is the smallest for which each point's offset o from the
    target satisfies |o . right| <= FRAME_FILL (D + o . forward) tan(h / 2)
    and likewise for up with the vertical half angle (a pinhole camera).
    """
    a, b, c = points_m @ right, points_m @ up, points_m @ forward
    target = (
        0.5 * (a.min() + a.max()) * right
        + 0.5 * (b.min() + b.max()) * up
        + 0.5 * (c.min() + c.max()) * forward
    )
    offset = points_m - target
    tan_v = FRAME_FILL * math.tan(math.radians(0.5 * fov_deg))
    tan_h = tan_v * FRAME_ASPECT
    depth = offset @ forward
    distance = max(
        float(np.max(np.abs(offset @ right) / tan_h - depth)),
        float(np.max(np.abs(offset @ up) / tan_v - depth)),
    )
    return CameraView(target - distance * forward, target, right, up, forward, fov_deg)


def legend_pose(
    points_m: np.ndarray, view: CameraView, aspect: float
) -> tuple[RigidTransform, float, float]:
    """Where the legend goes: above the points, centred, facing the camera.

    Args:
        points_m: the scene's points (m).
        view: the camera fitted to them (:func:`fit_view`): its axes, and the
            width of its view at the target, of which the legend gets
            LEGEND_WIDTH_FRACTION.
        aspect: the legend image's height / width.

    Returns:
        (X_WL of its lower-left corner, its width (m), its height (m)). The
        legend plane (``meshcat_text.image_plane``: x right, z up, facing
        -y) gets x -> right, z -> up, y -> forward.
    """
    right, up, forward = view.right, view.up, view.forward
    a, b, c = points_m @ right, points_m @ up, points_m @ forward
    half_angle = math.atan(FRAME_ASPECT * math.tan(math.radians(0.5 * view.fov_deg)))
    width = LEGEND_WIDTH_FRACTION * 2.0 * view.distance_m * math.tan(half_angle)
    height = aspect * width
    corner = (
        (0.5 * (a.min() + a.max()) - 0.5 * width) * right
        + (b.max() + LEGEND_GAP_M) * up
        + 0.5 * (c.min() + c.max()) * forward
    )
    rotation = RotationMatrix(np.column_stack([right, forward, up]))
    return RigidTransform(rotation, corner), width, height


def frame_view(meshcat: Meshcat, view: CameraView) -> None:
    """Sets Meshcat's default camera to ``view``; hides the floor grid and axes.

    Both lie at z = 0, the table top's height when the base is at the origin:
    they show through the table as stray lines and the grid cuts a standing
    person at the hips.
    """
    meshcat.SetCamera(Meshcat.PerspectiveCamera(fov=view.fov_deg))
    meshcat.SetCameraPose(camera_in_world=view.position_m, target_in_world=view.target_m)
    for path in ("/Grid", "/Axes"):
        meshcat.SetProperty(path, "visible", False)


class SceneFraming(NamedTuple):
    """The camera and the legend's place (:func:`frame_scene`)."""

    view: CameraView
    legend_pose: RigidTransform | None
    legend_width_m: float


def frame_scene(scenario, config, plant, robot_model, legend_aspect: float) -> SceneFraming:
    """The camera and the legend's place for an arm scene (module doc).

    Args:
        scenario: the ArmScenario (robot base, reference sweep).
        config: the scene's ArmSceneConfig (the person's parts and path).
        plant: the scene's finalized plant (its default state is q(0)).
        robot_model: the robot's model instance.
        legend_aspect: the legend image's height / width.
    """
    points, basis = scene_basis(scenario, config, plant, robot_model)
    return framed(points, basis, legend_aspect)


def scene_basis(scenario, config, plant, robot_model) -> tuple[np.ndarray, tuple]:
    """The scene's points that must be in view (m) and its view's (right, up, forward).

    Args as :func:`frame_scene` (without the legend).
    """
    robot_m, person_m = view_points_m(scenario, config, plant, robot_model)
    points = np.vstack([robot_m, person_m])
    occluders = robot_occluders_m(
        robot_points_m(plant, robot_model), sweep_points_m(scenario.reference)
    )
    basis = choose_basis(
        points, robot_m, person_m, occluders, person_samples_m(config), CAMERA_ELEVATION_DEG
    )
    return points, basis


def framed(points_m: np.ndarray, basis, legend_aspect: float | None) -> SceneFraming:
    """The camera along ``basis`` that fits ``points_m`` and the legend above them.

    Args:
        points_m: (K, 3) what must be in view (m).
        basis: the view's (right, up, forward) unit axes.
        legend_aspect: the legend image's height / width; None: no legend
            (the framing's legend pose is then None and its width 0).
    """
    right, up, forward = basis
    scene_view = fit_view(points_m, right, up, forward, CAMERA_FOV_DEG)
    if legend_aspect is None:
        return SceneFraming(scene_view, None, 0.0)
    pose, width, height = legend_pose(points_m, scene_view, legend_aspect)
    corners = np.array([pose.multiply([x, 0.0, z]) for x in (0.0, width) for z in (0.0, height)])
    view = fit_view(np.vstack([points_m, corners]), right, up, forward, CAMERA_FOV_DEG)
    return SceneFraming(view, pose, width)


class OrientedBoxes(NamedTuple):
    """Oriented boxes in world, as occluders (:func:`blocked`).

    Attributes:
        centres_m: (B, 3) the boxes' centres (m).
        rotations: (B, 3, 3) R_WB, the boxes' axes as columns.
        half_widths_m: (B, 3) half the edge lengths along those axes (m).
    """

    centres_m: np.ndarray
    rotations: np.ndarray
    half_widths_m: np.ndarray

    @classmethod
    def none(cls) -> "OrientedBoxes":
        """No boxes."""
        return cls(np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros((0, 3)))

    def long_axis(self) -> np.ndarray | None:
        """The largest box's longest axis (unit), if it is elongated; else None.

        Elongated: its longest half width is at least :data:`ELONGATED_RATIO`
        times the next (a capsule's axis; a sphere or a cube has none).
        """
        if len(self.centres_m) == 0:
            return None
        largest = int(np.argmax(np.prod(self.half_widths_m, axis=1)))
        half = self.half_widths_m[largest]
        order = np.argsort(half)
        if half[order[2]] < ELONGATED_RATIO * half[order[1]]:
            return None
        return self.rotations[largest][:, order[2]]

    def corners_m(self) -> np.ndarray:
        """The boxes' corners (8 B, 3) (m)."""
        signs = _box_corners(-np.ones(3), np.ones(3))  # (8, 3)
        local = signs[None, :, :] * self.half_widths_m[:, None, :]  # (B, 8, 3)
        world = np.einsum("bij,bkj->bki", self.rotations, local) + self.centres_m[:, None, :]
        return world.reshape(-1, 3)


def blocked(camera_m, points_m: np.ndarray, boxes: OrientedBoxes) -> np.ndarray:
    """Which points' lines of sight from the camera pass through a box.

    Args:
        camera_m: the camera (m).
        points_m: (K, 3) the points looked at (m).
        boxes: the occluders.

    Returns:
        (K,) booleans. A box that holds the point (within
        :data:`BOX_HOLDS_TOLERANCE_M`) does not hide it, as in :func:`hidden`.
    """
    points_m = np.atleast_2d(np.asarray(points_m, float))
    if len(boxes.centres_m) == 0:
        return np.zeros(len(points_m), bool)
    camera_m = np.asarray(camera_m, float)
    half = boxes.half_widths_m[None, :, :]  # (1, B, 3)
    # Both ends in each box's frame: x_B = R_WB^T (x_W - c).
    origin = np.einsum("bji,bj->bi", boxes.rotations, camera_m - boxes.centres_m)[None]
    ends = np.einsum("bji,kbj->kbi", boxes.rotations, points_m[:, None, :] - boxes.centres_m)
    holds = np.all(np.abs(ends) <= half + BOX_HOLDS_TOLERANCE_M, axis=2)  # (K, B)
    step = ends - origin  # the segment camera -> point, (K, B, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - origin) / step
        t2 = (half - origin) / step
    # A segment parallel to a slab is inside it for every t, or for none.
    parallel = np.abs(step) < 1e-12
    inside = np.abs(np.broadcast_to(origin, step.shape)) <= np.broadcast_to(half, step.shape)
    low = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    high = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    enter, leave = low.max(axis=2), high.min(axis=2)
    crossed = (enter <= leave) & (leave >= 0.0) & (enter <= 1.0)
    return (crossed & ~holds).any(axis=1)


def in_view(view: CameraView, points_m: np.ndarray, aspect: float = FRAME_ASPECT) -> np.ndarray:
    """Which points lie inside the camera's view frustum (a pinhole, ``aspect`` wide).

    Args:
        view: the camera.
        points_m: (K, 3) points (m).
        aspect: the view's width / height.

    Returns:
        (K,) booleans: in front of the camera and within both half angles.
    """
    offset = np.atleast_2d(np.asarray(points_m, float)) - view.position_m
    depth = offset @ view.forward
    tan_v = math.tan(math.radians(0.5 * view.fov_deg))
    return (
        (depth > 0.0)
        & (np.abs(offset @ view.right) <= depth * tan_v * aspect)
        & (np.abs(offset @ view.up) <= depth * tan_v)
    )


def _direction_angles(forward) -> tuple[float, float] | None:
    """(azimuth in rad, downward elevation in deg) of a view direction; None if vertical."""
    horizontal = float(np.hypot(forward[0], forward[1]))
    if horizontal < 1e-6:
        return None
    return math.atan2(forward[1], forward[0]), math.degrees(math.atan2(-forward[2], horizontal))


def contact_cost_matrix(normal, tcp_m, base_m, part_axis=None) -> np.ndarray:
    """M of a contact view's cost f^T M f (module doc), f the unit view direction.

    M = n n^T + (a a^T + p p^T) / 2: a line of sight along the normal n hides
    the gap between robot and person (weight 1); one along the arm's
    base-to-TCP direction a, or along the touched part's axis p, sees the
    arm or the part end-on (weight 1/2 each).

    Args:
        normal: the contact normal n (either sign).
        tcp_m: the TCP at the contact (m).
        base_m: the arm's base (m).
        part_axis: the touched part's long axis p (None: a round part, no term).

    Returns:
        (3, 3) symmetric M.
    """
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    reach = np.asarray(tcp_m, float) - np.asarray(base_m, float)
    a = reach / np.linalg.norm(reach) if np.linalg.norm(reach) > 1e-9 else np.zeros(3)
    matrix = np.outer(n, n) + 0.5 * np.outer(a, a)
    if part_axis is not None:
        axis = np.asarray(part_axis, float) / np.linalg.norm(part_axis)
        matrix += 0.5 * np.outer(axis, axis)
    return matrix


def contact_framing(
    contact_m,
    normal,
    tcp_m,
    base_m,
    points_m: np.ndarray,
    *,
    part_axis=None,
    boxes: OrientedBoxes | None = None,
    preferred_forward=None,
    legend_aspect: float | None = None,
) -> SceneFraming:
    """The camera that frames a contact and the TCP, by the rule of the module doc.

    Args:
        contact_m: the contact point (m).
        normal: the contact normal n (robot to person); its sign does not matter.
        tcp_m: the TCP at the contact (m).
        base_m: the arm's base (m).
        points_m: (K, 3) everything that must be in view (m); the contact
            point and the TCP are added.
        part_axis: the touched part's long axis (None: no such term).
        boxes: occluders at the contact (:func:`blocked`); None: none.
        preferred_forward: a unit view direction the cost pulls toward
            (:data:`SCENE_VIEW_WEIGHT`; the scene's view); None: no pull.
        legend_aspect: the legend's height / width (None: no legend).

    Returns:
        The framing (camera, legend pose and width).
    """
    contact_m, tcp_m = np.asarray(contact_m, float), np.asarray(tcp_m, float)
    boxes = OrientedBoxes.none() if boxes is None else boxes
    matrix = contact_cost_matrix(normal, tcp_m, base_m, part_axis)
    preferred = None if preferred_forward is None else np.asarray(preferred_forward, float)
    points = np.vstack([points_m, contact_m, tcp_m])
    looked_at = np.array([contact_m, tcp_m])
    # The two ideal directions (M's eigenvector of least eigenvalue, +-),
    # then a grid; elevations clamped to the allowed band.
    ideal = np.linalg.eigh(matrix)[1][:, 0]
    candidates = [
        angles for angles in (_direction_angles(ideal), _direction_angles(-ideal)) if angles
    ]
    elevations = np.arange(
        CONTACT_MIN_ELEVATION_DEG,
        CONTACT_MAX_ELEVATION_DEG + 1e-9,
        CONTACT_ELEVATION_STEP_DEG,
    )
    for azimuth_deg in np.arange(0.0, 360.0, CONTACT_AZIMUTH_STEP_DEG):
        candidates += [(math.radians(azimuth_deg), float(e)) for e in elevations]
    best = None
    for azimuth_rad, elevation_deg in candidates:
        elevation_deg = float(
            np.clip(elevation_deg, CONTACT_MIN_ELEVATION_DEG, CONTACT_MAX_ELEVATION_DEG)
        )
        framing = framed(points, view_basis(azimuth_rad, elevation_deg), legend_aspect)
        forward = framing.view.forward
        hidden_count = int(np.count_nonzero(blocked(framing.view.position_m, looked_at, boxes)))
        cost = float(forward @ matrix @ forward)
        if preferred is not None:
            cost += SCENE_VIEW_WEIGHT * 0.5 * (1.0 - float(forward @ preferred))
        key = (hidden_count, round(cost, 6))
        if best is None or key < best[0]:
            best = (key, framing)
    return best[1]


def scene_boxes(built, plant_state: np.ndarray, geometry_ids=None) -> OrientedBoxes:
    """Collision geometries' oriented boxes at a logged state (default: robot, table, person).

    Args:
        built: the arm diagram the state was logged from (its scene's
            geometries).
        plant_state: one column of ``ArmRunLog.plant_state``.
        geometry_ids: the geometries (None: the robot's, the table's and
            every obstacle's).

    Returns:
        Each geometry's oriented bounding box (Drake's
        ``GetObbInGeometryFrame``) in world; geometries without one (a
        half-space) are left out.
    """
    query = _posed_query(built, plant_state)
    inspector = query.inspector()
    arm = built.scene.arm
    ids = geometry_ids
    if ids is None:
        ids = [*arm.robot_geometry_ids, *arm.table_geometry_ids]
        for obstacle in arm.obstacles:
            ids += list(obstacle.geometry_ids)
    centres, rotations, halves = [], [], []
    for geometry_id in ids:
        obb = inspector.GetObbInGeometryFrame(geometry_id)
        if obb is None:
            continue
        X_WB = query.GetPoseInWorld(geometry_id) @ obb.pose()
        centres.append(X_WB.translation())
        rotations.append(X_WB.rotation().matrix())
        halves.append(obb.half_width())
    if not centres:
        return OrientedBoxes.none()
    return OrientedBoxes(np.array(centres), np.array(rotations), np.array(halves))


def _posed_query(built, plant_state: np.ndarray):
    """SceneGraph's QueryObject with the plant at ``plant_state`` (a fresh Context)."""
    arm = built.scene.arm
    context = built.diagram.CreateDefaultContext()
    arm.plant.SetPositionsAndVelocities(arm.plant.GetMyContextFromRoot(context), plant_state)
    scene_graph = arm.scene_graph
    return scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))


class FirstContact(NamedTuple):
    """The run's first robot-person contact (:func:`first_contact`).

    Attributes:
        tick: its first control tick (with contact force).
        time_s: that tick's time (s).
        obstacle_index: the touched obstacle (the largest force then).
        point_m: midway between the robot's and the person's closest points (m).
        normal: unit, from the robot toward the person.
        tcp_m: the TCP then (m).
    """

    tick: int
    time_s: float
    obstacle_index: int
    point_m: np.ndarray
    normal: np.ndarray
    tcp_m: np.ndarray


def first_contact(built, log) -> FirstContact | None:
    """Where and when a run's robot first touched the person; None if it never did.

    Args:
        built: the arm diagram of the run.
        log: its ``ArmRunLog``.
    """
    from msea_drake.scenes.arm.contact_analysis import CONTACT_FORCE_THRESHOLD_N
    from msea_drake.scenes.arm.contact_pairs import closest_geometry_pair

    touching = np.flatnonzero(log.contact_force_N > CONTACT_FORCE_THRESHOLD_N)
    if touching.size == 0:
        return None
    tick = int(touching[0])
    index = int(np.argmax(np.linalg.norm(log.human_forces_N[:, :, tick], axis=1)))
    query = _posed_query(built, log.plant_state[:, tick])
    arm = built.scene.arm
    pair = closest_geometry_pair(query, arm.robot_geometry_ids, arm.obstacles[index].geometry_ids)
    on_robot = query.GetPoseInWorld(pair.id_A) @ pair.p_ACa
    on_person = query.GetPoseInWorld(pair.id_B) @ pair.p_BCb
    tcp = np.array([log.task[f"tcp_{axis}_m"][tick] for axis in "xyz"])
    return FirstContact(
        tick=tick,
        time_s=float(log.time_s[tick]),
        obstacle_index=index,
        point_m=0.5 * (np.asarray(on_robot) + np.asarray(on_person)),
        normal=-np.asarray(pair.nhat_BA_W),
        tcp_m=tcp,
    )


def first_contact_framing(built, log, config, legend_aspect: float | None = None):
    """The replay's camera onto a run's first contact (module doc); None without one.

    Args:
        built: the arm diagram of the run.
        log: its ``ArmRunLog``.
        config: the scene's ArmSceneConfig (the person's parts and path).
        legend_aspect: the legend's height / width (None: no legend).

    Returns:
        (FirstContact, SceneFraming), or None if the robot never touched the person.
    """
    contact = first_contact(built, log)
    if contact is None:
        return None
    arm = built.scene.arm
    points, (_, _, forward) = scene_basis(built.scenario, config, arm.plant, arm.robot_model)
    state = log.plant_state[:, contact.tick]
    boxes = scene_boxes(built, state)
    part = scene_boxes(built, state, arm.obstacles[contact.obstacle_index].geometry_ids)
    margin = np.full(3, CONTACT_MARGIN_M)
    near = np.vstack(
        [
            _box_corners(contact.point_m - margin, contact.point_m + margin),
            _box_corners(contact.tcp_m - margin, contact.tcp_m + margin),
            part.corners_m(),
        ]
    )
    framing = contact_framing(
        contact.point_m,
        contact.normal,
        contact.tcp_m,
        built.scenario.robot.base_position_m,
        np.vstack([points, near]),
        part_axis=part.long_axis(),
        boxes=boxes,
        preferred_forward=forward,
        legend_aspect=legend_aspect,
    )
    return contact, framing


def frame_first_contact(built, log, config, meshcat: Meshcat):
    """Turns a recorded run's camera and legend onto its first contact (module doc).

    Called after the run, before ``StaticHtml()``: the camera and the legend
    are the Meshcat's static scene, so the replay opens on this view. The
    simulation is not touched. Without a contact the scene's framing stays.

    Args:
        built: the arm diagram of the run (built with ``meshcat``).
        log: its ``ArmRunLog``.
        config: the scene's ArmSceneConfig.
        meshcat: the Meshcat the run was recorded in.

    Returns:
        (FirstContact, SceneFraming), or None (no contact: nothing changed).
    """
    bubbles = built.diagram.GetSubsystemByName(BUBBLES_SYSTEM_NAME)
    found = first_contact_framing(built, log, config, bubbles.legend_aspect())
    if found is None:
        return None
    framing = found[1]
    bubbles.set_legend_pose(framing.legend_pose, framing.legend_width_m)
    # The legend was drawn when the run started: draw it again at its new
    # place and size, as ArmBubbleVisualizer does.
    shape, _ = image_plane(bubbles.legend_png(), framing.legend_width_m, "legend")
    meshcat.SetObject(bubbles.path("legend"), shape, Rgba(1.0, 1.0, 1.0, 1.0))
    meshcat.SetTransform(bubbles.path("legend"), framing.legend_pose)
    frame_view(meshcat, framing.view)
    return found


def scenario_framing(scenario, contact_model: str | None = None) -> SceneFraming:
    """:func:`frame_scene` for a scenario alone (builds its scene, no Meshcat).

    What ``build_arm_diagram(scenario, ..., meshcat=m)`` sets, for checks.
    """
    from pydrake.systems.framework import DiagramBuilder

    from msea_drake.scenes.arm.scene_config import scene_config
    from msea_drake.scenes.arm.world import add_arm_scene

    config = scene_config(scenario, contact_model)
    arm = add_arm_scene(DiagramBuilder(), config)
    return frame_scene(scenario, config, arm.plant, arm.robot_model, legend_aspect())


def legend_aspect() -> float:
    """The arm legend's height / width (the legend :func:`add_arm_visualization` draws)."""
    png = arm_legend_png(
        arm_legend_rows(NEWTONS_PER_M, CONTACT_FORCE_RGBA[:3], CONTACT_MOMENT_RGBA[:3])
    )
    width_px, height_px = png_size_px(png)
    return height_px / width_px


def add_arm_visualization(builder, scenario, config, arm, stack, task, meshcat: Meshcat):
    """Adds the arm's Meshcat visualisation (module doc) to an unbuilt diagram.

    Args:
        builder: the DiagramBuilder.
        scenario: the ArmScenario (robot base, reference sweep).
        config: the scene's ArmSceneConfig (the person's parts and path).
        arm: the ArmScene (plant, scene graph, robot model, obstacles).
        stack: the MSEA stack's handles (sensor, FSM, controller).
        task: the ArmTaskController.
        meshcat: where to draw.

    Returns:
        (the MeshcatVisualizer, the ArmBubbleVisualizer, the CameraView).
    """
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder,
        arm.scene_graph,
        meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration, publish_period=PUBLISH_PERIOD_S),
    )
    ContactVisualizer.AddToBuilder(
        builder,
        arm.plant,
        meshcat,
        ContactVisualizerParams(
            publish_period=PUBLISH_PERIOD_S,
            color=Rgba(*CONTACT_FORCE_RGBA),
            hydro_force_color=Rgba(*CONTACT_FORCE_RGBA),
            hydro_moment_color=Rgba(*CONTACT_MOMENT_RGBA),
            newtons_per_meter=NEWTONS_PER_M,
            newton_meters_per_meter=NEWTON_METERS_PER_M,
            radius=CONTACT_ARROW_RADIUS_M,
        ),
    )
    bubbles = ArmBubbleVisualizer(
        meshcat,
        len(arm.obstacles),
        publish_period_s=PUBLISH_PERIOD_S,
        newtons_per_m=NEWTONS_PER_M,
        force_rgb=CONTACT_FORCE_RGBA[:3],
        moment_rgb=CONTACT_MOMENT_RGBA[:3],
    )
    framing = frame_scene(scenario, config, arm.plant, arm.robot_model, bubbles.legend_aspect())
    bubbles.set_legend_pose(framing.legend_pose, framing.legend_width_m)
    frame_view(meshcat, framing.view)
    builder.AddNamedSystem(BUBBLES_SYSTEM_NAME, bubbles)
    builder.Connect(task.GetOutputPort("task_telemetry"), bubbles.GetInputPort("task_telemetry"))
    builder.Connect(
        stack.sensor.GetOutputPort("obstacle_witness_W"),
        bubbles.GetInputPort("obstacle_witness_W"),
    )
    builder.Connect(stack.fsm.GetOutputPort("decision"), bubbles.GetInputPort("decision"))
    builder.Connect(stack.controller.GetOutputPort("telemetry"), bubbles.GetInputPort("telemetry"))
    if stack.sensor.HasOutputPort("point_cloud"):
        add_point_cloud_visualization(builder, stack.sensor, meshcat)
    return visualizer, bubbles, framing.view


def add_point_cloud_visualization(builder, sensor, meshcat: Meshcat):
    """Adds the depth camera's point cloud and frustum (``/msea/camera``).

    Args:
        builder: the DiagramBuilder holding ``sensor``.
        sensor: a ``DepthRangeSensor`` (its ``point_cloud`` port, camera and pose).
        meshcat: where to draw.

    Returns:
        The PointCloudVisualizer (named :data:`CLOUD_SYSTEM_NAME`).
    """
    from msea_drake.perception.cloud_visualizer import PointCloudVisualizer

    cloud = builder.AddNamedSystem(
        CLOUD_SYSTEM_NAME,
        PointCloudVisualizer(
            meshcat,
            sensor.camera,
            sensor.X_WC,
            publish_period_s=PUBLISH_PERIOD_S,
            max_points_per_frame=sensor.camera.max_points_per_part,
        ),
    )
    builder.Connect(sensor.GetOutputPort("point_cloud"), cloud.GetInputPort("point_cloud"))
    return cloud
