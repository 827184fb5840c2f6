"""The replay's camera onto the run's first contact, from the geometry alone.

The replay (``msea_drake.scenes.arm.replay``) knows more than the scene's
framing (``msea_drake.scenes.arm.scene_framing``) once its run is recorded:
where and when the robot first touched the person. It then frames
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
framing, a box of :data:`CONTACT_MARGIN_M` about the contact point and
about the TCP, the touched part's boxes and the legend: the robot and the
person stay in view. The simulation is the same run either way: only the
viewer's camera and the legend's place change, after the run.
"""

import math
from typing import NamedTuple

import numpy as np
from pydrake.geometry import Meshcat, Rgba

from msea_drake.scenes.arm.scene_framing import (
    FRAME_ASPECT,
    CameraView,
    SceneFraming,
    box_corners,
    frame_view,
    framed,
    scene_basis,
    view_basis,
)
from msea_drake.scenes.arm.visualization import BUBBLES_SYSTEM_NAME
from msea_drake.systems.meshcat_text import image_plane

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
        signs = box_corners(-np.ones(3), np.ones(3))  # (8, 3)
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
        :data:`BOX_HOLDS_TOLERANCE_M`) does not hide it, as in
        :func:`~msea_drake.scenes.arm.scene_framing.hidden`.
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
    points, (_, _, forward) = scene_basis(
        built.scenario.reference, config, arm.plant, arm.robot_model
    )
    state = log.plant_state[:, contact.tick]
    boxes = scene_boxes(built, state)
    part = scene_boxes(built, state, arm.obstacles[contact.obstacle_index].geometry_ids)
    margin = np.full(3, CONTACT_MARGIN_M)
    near = np.vstack(
        [
            box_corners(contact.point_m - margin, contact.point_m + margin),
            box_corners(contact.tcp_m - margin, contact.tcp_m + margin),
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
