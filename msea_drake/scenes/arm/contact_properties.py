"""The arm scene's contact properties: the human's hydroelastic modulus, the robot's mesh
resolution and the proximity properties set on every geometry.

The contact law the module doc of ``msea_drake.scenes.arm.world`` derives
("Contact"): :func:`human_hydroelastic_modulus_Pa`,
:func:`energy_equivalent_contact_coefficient_N_per_m2`,
:func:`quadratic_contact_peak_force_N`, :func:`robot_resolution_hint_for_m`,
and the ``ProximityProperties`` that ``add_arm_scene`` assigns
(``_set_contact_properties``). Moved from ``msea_drake.scenes.arm.world``,
which re-exports the public names.
"""

import math

from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    CollisionFilterDeclaration,
    GeometryId,
    GeometrySet,
    ProximityProperties,
    RoleAssign,
    SceneGraph,
)
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from msea_drake.core.iso15066 import BodyRegion
from msea_drake.core.validation import require_non_negative, require_positive
from msea_drake.humans.scene import human_contact_properties, human_point_stiffness_N_per_m
from msea_drake.scenes.arm.world_config import ArmSceneConfig

#: The robot capsule radius (m) that ``robot_resolution_hint_m`` is given for.
RESOLUTION_REFERENCE_RADIUS_M = 0.02


def robot_resolution_hint_for_m(config: "ArmSceneConfig", shape) -> float:
    """The rigid-hydroelastic mesh edge (m) of one robot shape.

    ``robot_resolution_hint_m`` is the edge for a capsule of radius
    ``RESOLUTION_REFERENCE_RADIUS_M`` (the Panda's finger); other capsules
    get an edge proportional to their radius, i.e. the same number of edges
    around (the same relative accuracy of the contact law) at a fraction
    of the mesh size of a uniform edge on the 6-7 cm link capsules.
    """
    radius_m = getattr(shape, "radius", None)
    if radius_m is None:
        return config.scene.robot_resolution_hint_m
    scaled = config.scene.robot_resolution_hint_m * radius_m() / RESOLUTION_REFERENCE_RADIUS_M
    return min(max(scaled, config.scene.robot_resolution_hint_m), 0.1)


def energy_equivalent_contact_coefficient_N_per_m2(region: BodyRegion) -> float:
    """c (N/m^2) of F = c delta^2 storing F_T^2 / (2 k) at F = F_T.

    Args:
        region: The body region (k, F_T).

    Returns:
        c = 4 k^2 / (9 F_T).
    """
    return 4.0 * region.stiffness_N_per_m**2 / (9.0 * region.transient_force_limit_N)


def human_hydroelastic_modulus_Pa(
    region: BodyRegion, human_radius_m: float, robot_radius_m: float
) -> float:
    """Hydroelastic modulus E (Pa) of a compliant human capsule (module docstring).

    A rigid capsule of radius r crossing a compliant capsule of radius R at
    right angles gives F = pi E sqrt(r / R) delta^2 at small penetration
    delta; E is chosen so that this equals
    :func:`energy_equivalent_contact_coefficient_N_per_m2`.

    Args:
        region: The body region (k, F_T).
        human_radius_m: R (m), > 0.
        robot_radius_m: r (m), > 0, the robot capsule it is calibrated for.

    Returns:
        E (Pa).
    """
    R = require_positive("human_radius_m", human_radius_m)
    r = require_positive("robot_radius_m", robot_radius_m)
    return energy_equivalent_contact_coefficient_N_per_m2(region) / (math.pi * math.sqrt(r / R))


def quadratic_contact_peak_force_N(
    closing_speed_m_per_s: float, reduced_mass_kg: float, contact_coefficient_N_per_m2: float
) -> float:
    """Impact peak of a contact F = c delta^2 (energy balance, no dissipation).

    (1/2) mu v^2 = c delta^3 / 3 at the peak, so F = (3/2 mu v^2 sqrt(c))^(2/3).
    Compare with the linear ISO model F = v sqrt(mu k).

    Args:
        closing_speed_m_per_s: v (m/s), >= 0.
        reduced_mass_kg: mu = m_u m_H / (m_u + m_H) (kg), > 0.
        contact_coefficient_N_per_m2: c (N/m^2), > 0.

    Returns:
        The peak force (N).
    """
    v = require_non_negative("closing_speed_m_per_s", closing_speed_m_per_s)
    mu = require_positive("reduced_mass_kg", reduced_mass_kg)
    c = require_positive("contact_coefficient_N_per_m2", contact_coefficient_N_per_m2)
    return (1.5 * mu * v * v * math.sqrt(c)) ** (2.0 / 3.0)


def _set_proximity(
    scene_graph: SceneGraph, plant: MultibodyPlant, geometry_id: GeometryId, properties
) -> None:
    scene_graph.AssignRole(plant.get_source_id(), geometry_id, properties, RoleAssign.kReplace)


def _contact_material(config: ArmSceneConfig, point_stiffness_N_per_m: float):
    properties = ProximityProperties()
    mu = config.scene.friction_coefficient
    AddContactMaterial(
        dissipation=config.scene.hunt_crossley_dissipation_s_per_m,
        point_stiffness=point_stiffness_N_per_m,
        friction=CoulombFriction(mu, mu),
        properties=properties,
    )
    properties.AddProperty("material", "relaxation_time", config.relaxation_time_s)
    return properties


def _set_contact_properties(
    config: ArmSceneConfig,
    plant: MultibodyPlant,
    scene_graph: SceneGraph,
    robot_model: ModelInstanceIndex,
    human: list,
) -> tuple[GeometryId, ...]:
    """Assigns every geometry's proximity properties and the collision filters."""
    robot_ids = []
    for body_index in plant.GetBodyIndices(robot_model):
        robot_ids.extend(plant.GetCollisionGeometriesForBody(plant.get_body(body_index)))
    inspector = scene_graph.model_inspector()
    for geometry_id in robot_ids:
        properties = _contact_material(config, config.robot_point_stiffness_N_per_m)
        AddRigidHydroelasticProperties(
            robot_resolution_hint_for_m(config, inspector.GetShape(geometry_id)), properties
        )
        _set_proximity(scene_graph, plant, geometry_id, properties)

    human_ids = []
    for model in human:
        body = plant.GetBodyByName(model.name, model.model_instance)
        for geometry_id in plant.GetCollisionGeometriesForBody(body):
            # In series with the robot's stiffness (eq. (3)) this is exactly k.
            properties = _contact_material(
                config,
                human_point_stiffness_N_per_m(model.part, config.robot_point_stiffness_N_per_m),
            )
            human_contact_properties(
                properties,
                model.part,
                config.scene.human_resolution_hint_m,
                config.hydroelastic_reference_robot_radius_m,
            )
            _set_proximity(scene_graph, plant, geometry_id, properties)
            human_ids.append(geometry_id)

    table_body = plant.GetBodyByName("table")
    table_ids = plant.GetCollisionGeometriesForBody(table_body)
    for geometry_id in table_ids:
        properties = _contact_material(config, config.table_point_stiffness_N_per_m)
        AddCompliantHydroelasticProperties(
            max(config.scene.table_size_m), config.table_hydroelastic_modulus_Pa, properties
        )
        _set_proximity(scene_graph, plant, geometry_id, properties)

    manager = scene_graph.collision_filter_manager()
    manager.Apply(CollisionFilterDeclaration().ExcludeWithin(GeometrySet(robot_ids)))
    manager.Apply(CollisionFilterDeclaration().ExcludeWithin(GeometrySet(human_ids)))
    # The table is the arm's mount: a model's collision geometry is often
    # larger than the links (fitted capsules, hulls), and the links that sit
    # on the table would touch it from the start.
    manager.Apply(
        CollisionFilterDeclaration().ExcludeBetween(GeometrySet(robot_ids), GeometrySet(table_ids))
    )
    # The person stands at the table and holds its parts clear of it (every
    # part starts out of it, tests/test_humans.py): the table pairs would
    # only cost the plant's and the range sensor's broadphase. A person that
    # lays a hand on the table (the clamp) keeps them.
    if not config.scene.human_table_contact:
        manager.Apply(
            CollisionFilterDeclaration().ExcludeBetween(
                GeometrySet(human_ids), GeometrySet(table_ids)
            )
        )
    return tuple(robot_ids)
