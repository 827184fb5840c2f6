"""The arm's contact-pair queries: the closest robot/obstacle pair, the contact surfaces
and the contact force on a body.

:func:`closest_contact_pair` (for the impact model), the analytic capsule
pairs it is computed from (:func:`analytic_capsule_pair`,
:func:`closest_geometry_pair`), :func:`robot_contact_surfaces` (hydroelastic
area and pressure) and :func:`contact_force_on_body_N`. Moved from
``msea_drake.scenes.arm.diagram``, which re-exports them.
"""

import dataclasses

import numpy as np

from msea_drake.scenes.arm.handles import ArmDiagram
from msea_drake.scenes.arm.world import ArmScene


@dataclasses.dataclass(frozen=True)
class ContactPair:
    """The closest robot/obstacle geometry pair at one instant, for the impact model.

    Attributes:
        obstacle_index: which obstacle.
        robot_geometry: the robot geometry's name.
        distance_m: their signed distance (m).
        normal_W: u, from the robot toward the obstacle.
        robot_radius_m: the robot capsule's radius (m); None when the robot
            geometry is not a capsule (a convex hull, a box).
        robot_on_cap: True if the robot's witness point is on a spherical cap.
        robot_axis_W: the robot capsule's axis (world), or None.
        obstacle_radius_m: the obstacle capsule's radius (m).
        obstacle_on_cap: True on the obstacle's cap.
        obstacle_axis_W: the obstacle capsule's axis (world).
        obstacle_modulus_Pa: the obstacle's hydroelastic modulus (Pa), or None.
        relative_velocity_W: the robot's witness point's velocity minus the
            obstacle's (m/s), world.
    """

    obstacle_index: int
    robot_geometry: str
    distance_m: float
    normal_W: np.ndarray
    robot_radius_m: float
    robot_on_cap: bool
    robot_axis_W: np.ndarray
    obstacle_radius_m: float
    obstacle_on_cap: bool
    obstacle_axis_W: np.ndarray
    obstacle_modulus_Pa: float | None
    relative_velocity_W: np.ndarray


@dataclasses.dataclass(frozen=True)
class AnalyticPair:
    """A SignedDistancePair's fields, computed without Drake's narrow phase.

    Attributes:
        id_A, id_B: the geometries.
        distance: signed distance (m).
        p_ACa, p_BCb: the witness points in each geometry's frame (m).
        nhat_BA_W: unit normal from B toward A, world.
    """

    id_A: object
    id_B: object
    distance: float
    p_ACa: np.ndarray
    p_BCb: np.ndarray
    nhat_BA_W: np.ndarray


def _segment(shape) -> tuple[float, float] | None:
    """(half length, radius) (m) of a capsule or a sphere (a capsule of length 0)."""
    from pydrake.geometry import Capsule, Sphere

    if isinstance(shape, Capsule):
        return 0.5 * shape.length(), shape.radius()
    if isinstance(shape, Sphere):
        return 0.0, shape.radius()
    return None


def analytic_capsule_pair(query, id_A, id_B) -> AnalyticPair | None:
    """The closest points of two capsules (or spheres) from their segments.

    The fallback for a pair whose narrow-phase query throws (FCL's GJK/EPA
    can, for two capsules within ~1e-14 m of touching: docs/reliability.md).
    A capsule is the set of points within its radius of its segment (its
    frame's z axis, length ``length()``), so the closest points of the two
    segments (``core.depth_geometry.segments_closest``) give the exact
    signed distance |P_B - P_A| - r_A - r_B and the normal along P_B - P_A.

    Returns:
        The pair, or None if either shape is neither a capsule nor a sphere.
    """
    from msea_drake.core.depth_geometry import segments_closest

    inspector = query.inspector()
    a = _segment(inspector.GetShape(id_A))
    b = _segment(inspector.GetShape(id_B))
    if a is None or b is None:
        return None
    X_WA = query.GetPoseInWorld(id_A)
    X_WB = query.GetPoseInWorld(id_B)
    axis_A = X_WA.rotation().col(2)
    axis_B = X_WB.rotation().col(2)
    on_A, on_B = segments_closest(
        X_WA.translation()[np.newaxis],
        axis_A[np.newaxis],
        a[0],
        X_WB.translation()[np.newaxis],
        axis_B[np.newaxis],
        b[0],
    )
    gap_W = on_B[0] - on_A[0]
    length = float(np.linalg.norm(gap_W))
    if length > 1e-12:
        normal_AB = gap_W / length
    else:
        # The segments cross: any direction normal to both is a normal.
        normal_AB = np.cross(axis_A, axis_B)
        if np.linalg.norm(normal_AB) < 1e-12:
            normal_AB = np.cross(axis_A, [1.0, 0.0, 0.0])
            if np.linalg.norm(normal_AB) < 1e-12:
                normal_AB = np.cross(axis_A, [0.0, 1.0, 0.0])
        normal_AB = normal_AB / np.linalg.norm(normal_AB)
    p_WCa = on_A[0] + a[1] * normal_AB
    p_WCb = on_B[0] - b[1] * normal_AB
    return AnalyticPair(
        id_A=id_A,
        id_B=id_B,
        distance=length - a[1] - b[1],
        p_ACa=X_WA.inverse() @ p_WCa,
        p_BCb=X_WB.inverse() @ p_WCb,
        nhat_BA_W=-normal_AB,
    )


def closest_geometry_pair(query, robot_ids, obstacle_ids):
    """The closest (robot, obstacle) pair, robot = A, over every combination.

    A pair whose narrow-phase query throws (``RuntimeError``) is computed
    from its segments instead (:func:`analytic_capsule_pair`), so the
    post-run analysis never ends on the same touching capsules the range
    sensor already survives; a non-capsule pair that throws is skipped.

    Returns:
        A SignedDistancePair (or :class:`AnalyticPair`) of least distance.

    Raises:
        RuntimeError: if no pair could be computed at all.
    """
    best = None
    for robot_id in robot_ids:
        for obstacle_id in obstacle_ids:
            try:
                pair = query.ComputeSignedDistancePairClosestPoints(robot_id, obstacle_id)
            except RuntimeError:
                pair = analytic_capsule_pair(query, robot_id, obstacle_id)
                if pair is None:
                    continue
            if best is None or pair.distance < best.distance:
                best = pair
    if best is None:
        raise RuntimeError("no robot-obstacle geometry pair could be queried")
    return best


def closest_contact_pair(built: ArmDiagram, plant_state: np.ndarray, obstacle_index: int):
    """Re-poses the scene at a logged plant state and finds the closest capsule pair.

    Args:
        built: the diagram the state was logged from.
        plant_state: one column of ``ArmRunLog.plant_state``.
        obstacle_index: the obstacle.

    Returns:
        A :class:`ContactPair`.
    """
    from pydrake.geometry import Capsule, Role

    arm = built.scene.arm
    plant = arm.plant
    context = built.diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    plant.SetPositionsAndVelocities(plant_context, plant_state)
    scene_graph = arm.scene_graph
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    inspector = query.inspector()
    obstacle = arm.obstacles[obstacle_index]
    best = closest_geometry_pair(query, arm.robot_geometry_ids, obstacle.geometry_ids)

    def capsule(geometry_id, point_G):
        """(radius, on a cap, axis) of a capsule; (None, False, None) for other shapes."""
        shape = inspector.GetShape(geometry_id)
        if not isinstance(shape, Capsule):
            return None, False, None
        axis_W = query.GetPoseInWorld(geometry_id).rotation().col(2)
        on_cap = abs(float(point_G[2])) > 0.5 * shape.length() + 1e-9
        return shape.radius(), on_cap, np.asarray(axis_W)

    robot_radius, robot_cap, robot_axis = capsule(best.id_A, best.p_ACa)
    obstacle_radius, obstacle_cap, obstacle_axis = capsule(best.id_B, best.p_BCb)
    properties = inspector.GetProperties(best.id_B, Role.kProximity)
    modulus = None
    if properties.HasProperty("hydroelastic", "hydroelastic_modulus"):
        modulus = float(properties.GetProperty("hydroelastic", "hydroelastic_modulus"))

    def point_velocity(geometry_id, point_W):
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id))
        velocity = body.EvalSpatialVelocityInWorld(plant_context)
        origin = body.EvalPoseInWorld(plant_context).translation()
        return velocity.translational() + np.cross(velocity.rotational(), point_W - origin)

    p_WCa = query.GetPoseInWorld(best.id_A) @ best.p_ACa
    p_WCb = query.GetPoseInWorld(best.id_B) @ best.p_BCb
    relative = point_velocity(best.id_A, p_WCa) - point_velocity(best.id_B, p_WCb)
    return ContactPair(
        obstacle_index=obstacle_index,
        robot_geometry=inspector.GetName(best.id_A),
        distance_m=float(best.distance),
        normal_W=-np.asarray(best.nhat_BA_W),
        robot_radius_m=robot_radius,
        robot_on_cap=robot_cap,
        robot_axis_W=robot_axis,
        obstacle_radius_m=obstacle_radius,
        obstacle_on_cap=obstacle_cap,
        obstacle_axis_W=obstacle_axis,
        obstacle_modulus_Pa=modulus,
        relative_velocity_W=relative,
    )


def robot_contact_surfaces(built: ArmDiagram, plant_states, obstacle_index: int) -> list:
    """The robot-obstacle hydroelastic contact surfaces at logged plant states.

    Re-poses the scene at each state (the contact surface is geometry: the
    one the plant's step at that state used) and keeps the surfaces between
    a robot geometry and the obstacle's; the pressure is the surface's
    hydroelastic pressure field e_MN.

    Args:
        built: the diagram the states were logged from.
        plant_states: columns of ``ArmRunLog.plant_state`` (iterable).
        obstacle_index: the obstacle.

    Returns:
        Per state (area m^2, peak pressure Pa) summed / maximised over the
        robot's surfaces with the obstacle, or None where there is none (no
        contact, or point contact: the area is unknown).
    """
    from pydrake.geometry import HydroelasticContactRepresentation

    arm = built.scene.arm
    plant = arm.plant
    context = built.diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    graph_context = arm.scene_graph.GetMyContextFromRoot(context)
    robot_ids = set(arm.robot_geometry_ids)
    obstacle_ids = set(arm.obstacles[obstacle_index].geometry_ids)
    representation = HydroelasticContactRepresentation.kPolygon
    result = []
    for state in plant_states:
        plant.SetPositionsAndVelocities(plant_context, state)
        query = arm.scene_graph.get_query_output_port().Eval(graph_context)
        surfaces, _ = query.ComputeContactSurfacesWithFallback(representation)
        area_m2, peak_Pa = 0.0, None
        for surface in surfaces:
            pair = {surface.id_M(), surface.id_N()}
            if not (pair & robot_ids and pair & obstacle_ids):
                continue
            field = surface.poly_e_MN() if not surface.is_triangle() else surface.tri_e_MN()
            pressures = [field.EvaluateAtVertex(v) for v in range(surface.num_vertices())]
            area_m2 += surface.total_area()
            peak_Pa = max(max(pressures), peak_Pa or 0.0)
        result.append(None if peak_Pa is None else (area_m2, peak_Pa))
    return result


def contact_force_on_body_N(arm: ArmScene, results, body_index) -> np.ndarray:
    """The sum of the ContactResults forces on one body (N, world).

    Point pairs report the force on body B, hydroelastic contacts the force
    on the body of geometry M (``F_Ac_W``); the opposite body gets the
    negative.

    Args:
        arm: the scene.
        results: the plant's ContactResults.
        body_index: the body.
    """
    inspector = arm.scene_graph.model_inspector()
    plant = arm.plant

    def body_of(geometry_id):
        return plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id)).index()

    total = np.zeros(3)
    for index in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(index)
        if info.bodyB_index() == body_index:
            total += info.contact_force()
        elif info.bodyA_index() == body_index:
            total -= info.contact_force()
    for index in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(index)
        surface = info.contact_surface()
        force = info.F_Ac_W().translational()
        if body_of(surface.id_M()) == body_index:
            total += force
        elif body_of(surface.id_N()) == body_index:
            total -= force
    return total
