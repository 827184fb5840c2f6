"""The arm scene's camera: where Meshcat looks from, and where the legend goes.

:func:`frame_scene` is the camera that ``add_arm_visualization``
(``msea_drake.scenes.arm.visualization``) sets, so ``msea-drake view arm``
and the recorded ``replay.html`` open on it; :func:`frame_view` sets a
:class:`CameraView` in a Meshcat. The replay turns it onto the first contact
once its run is recorded (``msea_drake.scenes.arm.contact_framing``).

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
"""

import dataclasses
import math
from typing import NamedTuple

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform, RotationMatrix

from msea_drake.humans.parts import part_centre_m
from msea_drake.humans.scene import HumanPathGeometry, part_axis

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


def box_corners(low, high) -> np.ndarray:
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
            corners.append(box_corners(centre - pad, centre + pad))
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
    return reference.sweep_box_corners_m()


def view_points_m(reference, config, plant, robot_model) -> tuple[np.ndarray, np.ndarray]:
    """(robot side, person) points (m) that must be in view (module doc)."""
    base = np.array(config.robot.base_position_m)
    links = robot_points_m(plant, robot_model)
    padded = np.concatenate(
        [box_corners(p - ROBOT_LINK_PADDING_M, p + ROBOT_LINK_PADDING_M) for p in links]
    )
    robot = np.vstack([base, padded, sweep_points_m(reference)])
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


def frame_scene(reference, config, plant, robot_model, legend_aspect: float) -> SceneFraming:
    """The camera and the legend's place for an arm scene (module doc).

    Args:
        reference: the TCP's CartesianReference (its sweep).
        config: the scene's ArmSceneConfig (the robot's base, the person's
            parts and path).
        plant: the scene's finalized plant (its default state is q(0)).
        robot_model: the robot's model instance.
        legend_aspect: the legend image's height / width.
    """
    points, basis = scene_basis(reference, config, plant, robot_model)
    return framed(points, basis, legend_aspect)


def scene_basis(reference, config, plant, robot_model) -> tuple[np.ndarray, tuple]:
    """The scene's points that must be in view (m) and its view's (right, up, forward).

    Args as :func:`frame_scene` (without the legend).
    """
    robot_m, person_m = view_points_m(reference, config, plant, robot_model)
    points = np.vstack([robot_m, person_m])
    occluders = robot_occluders_m(robot_points_m(plant, robot_model), sweep_points_m(reference))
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
