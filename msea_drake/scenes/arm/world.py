"""The arm scene: an arm (default: the 7-DOF Panda) on a table, a person, contact.

``add_arm_scene(builder, config)`` adds a MultibodyPlant + SceneGraph (from
the config's ``MultibodyPlantConfig``), the Panda of ``urdf/panda.urdf``
welded on the table top, the table, and the human: a hand and a forearm,
each a capsule on its own x/y/z prismatic joints, held by a soft PD on a
periodic path that reaches into the robot's workspace. It finalizes the plant
and returns an :class:`ArmScene` with the ports and handles a controller
stack needs. ``make_arm_control_plant()`` builds the robot-only plant a
controller evaluates M(q), Jacobians and gravity on (as
RussTedrake/manipulation's station does).

Human model (ISO/TS 15066's two-mass, one-spring transient contact):

- Each body region is a separate body with the region's effective mass m_H
  (hand 0.6 kg, forearm 2 kg, ``msea_drake.core.iso15066``) on three
  prismatic joints, so a contact on the hand meets exactly m_H (the standard's
  model), not the whole arm. Gravity is disabled on the human: the person
  holds the arm up; the path is where the person wants the hand to be. A
  part that ``rests_on_table`` is the exception: its weight lies on the
  table (gravity on, no vertical hold).
- Drake has no kinematic bodies: the path is imposed by the plant's implicit
  PD (``<drake:controller_gains>`` on the transmissions), fed the desired
  state from C++ ``Sine`` sources. The hold is soft, about 1e3 N/m and
  critically damped: a stiff PD (the slider's 1e7 N/m) would set the contact
  force itself; a person's arm yields. At 1e3 N/m against the region
  stiffness (40-75 N/mm) the PD changes an impact peak by < 2 %.
- The joint coordinates are relative to a reference point (the path
  midpoint; for the forearm shifted back along the reach axis), so they stay
  small (see ``urdf/obstacle.urdf`` for why that matters for SAP). The
  obstacles' state ports are in world coordinates.
- The hand and forearm do not collide with each other; the robot does not
  collide with itself nor with the table it is mounted on
  (``CollisionFilterDeclaration``: fitted capsules and hulls of a model's
  base links would touch the table from the start), nor, by default, the
  person with the table (it stands clear of it; the pairs would only cost
  broadphase time in the plant and the range sensor). With
  ``human_table_contact`` the person-table pairs are kept (a hand lying on
  the table, pressed into it: the clamp); no part may then start inside the
  table (checked at build time, :func:`check_human_table_start`), and the
  contact force "on the human" counts only the robot-person pairs
  (``msea_drake.systems.contact_forces``), not the table's support.

Contact (properties set with ``ProximityProperties`` in code):

- "hydroelastic_with_fallback" (default) or "hydroelastic": the robot's
  capsules are rigid hydroelastic (with a resolution hint: without
  rigid-hydroelastic properties the robot's contacts silently fall back to
  point contact); the human capsules are compliant hydroelastic. The
  modulus is chosen so that the contact is ISO-like (see
  :func:`human_hydroelastic_modulus_Pa`): hydroelastic contact between a
  rigid capsule (radius r) crossing a compliant capsule (radius R, pressure
  E x depth / R) at right angles is not a linear spring but
  F = c delta^2 with c = pi E sqrt(r / R) (small-penetration integral of the
  pressure over the elliptic patch). E is chosen so that at the region's
  transient force limit F_T the contact has stored exactly the ISO energy
  F_T^2 / (2 k), i.e. c = 4 k^2 / (9 F_T). An impact that peaks at F_T then
  peaks exactly where the ISO transient model F = v sqrt(mu k) says; at
  other speeds the quadratic law gives
  F = (3/2 mu v^2 sqrt(c))^(2/3) (:func:`quadratic_contact_peak_force_N`),
  i.e. (F_lin / F_T)^(1/3) times the linear prediction F_lin (0.79 at
  F_lin = F_T / 2). r is a reference radius (default 4 cm, the Panda hand's
  and wrist's); other robot capsules change c by sqrt(r / r_ref).
- Mesh resolution: the rigid robot meshes have 5 mm edges for a 2 cm
  capsule, scaled with each capsule's radius
  (:func:`robot_resolution_hint_for_m`), the compliant human meshes 1 cm
  (5 mm gave the same impact peaks within 0.3 N at ~15 % more wall time).
  Coarser meshes (2 cm edges: ~6 around the Panda's finger) lie up to 2.7 mm
  inside the smooth capsules, and the contact is then far softer than
  F = c delta^2 at the millimetre depths an impact reaches (docs/arm.md).
- "point": the human's point stiffness is set so that in series with the
  robot's (eq. (3)) it is exactly the region's k; a linear spring, so the
  ISO transient model holds at every speed.
- Hunt-Crossley dissipation (used by "lagged" and "similar") and a SAP
  relaxation time on every geometry: contact without dissipation failed to
  converge on fast impacts (see the slider scene).

This module builds the scene (:func:`add_arm_scene`, :class:`ArmScene`, the
table and its start check); its parts are modules of their own, whose names
it re-exports: the configuration (``msea_drake.scenes.arm.world_config``),
our Panda's URDF and values (``panda``), the contact properties
(``contact_properties``) and the controller's robot-only plant
(``control_plant``).
"""

import dataclasses
from pathlib import Path

import numpy as np
from pydrake.geometry import GeometryId, SceneGraph
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Context, DiagramBuilder, InputPort, OutputPort

from msea_drake.diagrams.scene_types import SceneObstacle
from msea_drake.humans.scene import HumanPathGeometry, add_human_models, connect_human_motion
from msea_drake.robots.model import add_robot_model, robot_model_info
from msea_drake.scenes.arm.contact_properties import (
    RESOLUTION_REFERENCE_RADIUS_M,
    _set_contact_properties,
    energy_equivalent_contact_coefficient_N_per_m2,
    human_hydroelastic_modulus_Pa,
    quadratic_contact_peak_force_N,
    robot_resolution_hint_for_m,
)
from msea_drake.scenes.arm.control_plant import ArmControlPlant, make_arm_control_plant
from msea_drake.scenes.arm.panda import (
    _DRAKE_NAMESPACE,
    DEFAULT_URDF_DIRECTORY,
    MESH_VISUAL_CHOICES,
    PANDA_HOME_POSITION_RAD,
    PANDA_MESH_LINKS,
    PANDA_MODEL,
    PANDA_POSITION_LIMITS_RAD,
    PANDA_TORQUE_LIMITS_N_M,
    PANDA_URDF_FILENAME,
    _resolve_mesh_directory,
    panda_mesh_directory,
    panda_urdf_text,
)
from msea_drake.scenes.arm.world_config import (
    ArmSceneConfig,
    HumanPathConfig,
    default_plant_config,
)

__all__ = [
    "DEFAULT_URDF_DIRECTORY",
    "MESH_VISUAL_CHOICES",
    "PANDA_HOME_POSITION_RAD",
    "PANDA_MESH_LINKS",
    "PANDA_MODEL",
    "PANDA_POSITION_LIMITS_RAD",
    "PANDA_TORQUE_LIMITS_N_M",
    "PANDA_URDF_FILENAME",
    "RESOLUTION_REFERENCE_RADIUS_M",
    "TABLE_START_TOLERANCE_M",
    "ArmControlPlant",
    "ArmScene",
    "ArmSceneConfig",
    "HumanPathConfig",
    "add_arm_scene",
    "check_human_table_start",
    "default_plant_config",
    "energy_equivalent_contact_coefficient_N_per_m2",
    "human_hydroelastic_modulus_Pa",
    "make_arm_control_plant",
    "panda_mesh_directory",
    "panda_urdf_text",
    "quadratic_contact_peak_force_N",
    "robot_resolution_hint_for_m",
]


def _panda_text_with_meshes(config: "ArmSceneConfig", urdf_directory: Path) -> str | None:
    """The default Panda's URDF with its real meshes as visuals, or None."""
    if config.mesh_visuals == "capsules":
        return None
    if config.robot.model != PANDA_MODEL:
        if config.mesh_visuals == "meshes":
            raise ValueError(
                "mesh_visuals = 'meshes' is not allowed with robot.model = "
                f"{config.robot.model!r}: only the default Panda has a mesh variant (any other "
                "model is drawn with its own visuals)"
            )
        return None
    mesh_directory = _resolve_mesh_directory(config.mesh_visuals)
    if mesh_directory is None:
        return None
    return panda_urdf_text(mesh_directory, urdf_directory)


def _table_urdf_text(config: ArmSceneConfig) -> str:
    size = " ".join(repr(value) for value in config.scene.table_size_m)
    x_m, y_m = config.scene.table_center_xy_m
    z_m = config.robot.base_position_m[2] - 0.5 * config.scene.table_size_m[2]
    origin = f'<origin xyz="{x_m!r} {y_m!r} {z_m!r}"/>'
    return (
        f'<robot name="table" xmlns:drake="{_DRAKE_NAMESPACE}"><link name="table">'
        '<inertial><mass value="20"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" '
        'iyz="0"/></inertial>'
        f'<visual name="table_visual">{origin}<geometry><box size="{size}"/></geometry>'
        '<material name="wood"><color rgba="0.6 0.45 0.3 1"/></material></visual>'
        f'<collision name="table_collision">{origin}<geometry><box size="{size}"/>'
        "</geometry></collision></link></robot>"
    )


@dataclasses.dataclass(frozen=True)
class ArmScene:
    """Handles to the scene that :func:`add_arm_scene` built.

    Attributes:
        plant: The finalized MultibodyPlant.
        scene_graph: Its SceneGraph.
        robot_model: The Panda's model instance.
        robot_actuation_input_port: Joint torques (7,) (N m), clamped by the
            plant to the effort limits.
        robot_state_output_port: [q (rad), v (rad/s)] (14,).
        contact_results_output_port: The plant's ContactResults (abstract).
        robot_geometry_ids: The Panda's collision geometries (14 capsules).
        obstacles: The person's parts (default: the hand and the
            forearm), in ``ArmSceneConfig.parts`` order.
        sensor_broadphase_distance_m: the range sensor's broadphase
            distance D (m), or None (``ArmSceneConfig``).
        human_table_contact: whether the person touches the table
            (``ArmSceneConfig.human_table_contact``): then the contact force
            on a part is not the plant's generalized contact force on it.
        table_geometry_ids: the table's collision geometries.
    """

    plant: MultibodyPlant
    scene_graph: SceneGraph
    robot_model: ModelInstanceIndex
    robot_actuation_input_port: InputPort
    robot_state_output_port: OutputPort
    contact_results_output_port: OutputPort
    robot_geometry_ids: tuple[GeometryId, ...]
    obstacles: tuple[SceneObstacle, ...]
    sensor_broadphase_distance_m: float | None = None
    human_table_contact: bool = False
    table_geometry_ids: tuple[GeometryId, ...] = ()
    initial_velocities: dataclasses.InitVar[tuple[tuple[ModelInstanceIndex, np.ndarray], ...]] = ()

    def __post_init__(self, initial_velocities) -> None:
        object.__setattr__(self, "_initial_velocities", tuple(initial_velocities))

    def set_initial_state(self, root_context: Context) -> None:
        """Sets the plant's state to the configured initial state.

        Positions are the plant's defaults (the robot's q(0), the human on
        its path at t = 0); a default Context has zero velocities (Drake
        1.51 has no default joint velocity), so the human's path velocity at
        t = 0 is set here.

        Args:
            root_context: A Context of the diagram that contains the scene.
        """
        plant_context = self.plant.GetMyContextFromRoot(root_context)
        self.plant.SetDefaultState(plant_context, plant_context.get_mutable_state())
        for model_instance, velocity in self._initial_velocities:
            self.plant.SetVelocities(plant_context, model_instance, velocity)


def add_arm_scene(
    builder: DiagramBuilder,
    config: ArmSceneConfig | None = None,
) -> ArmScene:
    """Adds the arm scene to a DiagramBuilder and finalizes the plant.

    The robot's actuation input is left unconnected (the caller connects its
    controller); the human's desired-state inputs are connected to the path
    sources.

    Args:
        builder: The builder to add to.
        config: Scene parameters (default :class:`ArmSceneConfig`).

    Returns:
        The scene's handles and ports.

    Raises:
        ValueError: If ``mesh_visuals = "meshes"`` and the meshes are missing.
    """
    if config is None:
        config = ArmSceneConfig()
    plant, scene_graph = AddMultibodyPlant(config.plant, builder)
    robot_model = add_robot_model(
        plant, config.robot, model_text=_panda_text_with_meshes(config, DEFAULT_URDF_DIRECTORY)
    )
    parser = Parser(plant)
    (table_model,) = parser.AddModelsFromString(_table_urdf_text(config), "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("table", table_model))

    path = HumanPathGeometry.of(config.scene.human_path)
    human = add_human_models(
        plant,
        parser,
        config.scene.parts,
        path,
        config.scene.human_hold_stiffness_N_per_m,
        config.human_hold_damping_ratio,
    )

    robot_geometry_ids = _set_contact_properties(config, plant, scene_graph, robot_model, human)
    plant.Finalize()
    table_geometry_ids = tuple(plant.GetCollisionGeometriesForBody(plant.GetBodyByName("table")))
    if config.scene.human_table_contact:
        check_human_table_start(config, plant, scene_graph, human, table_geometry_ids)
    robot_model_info(plant, robot_model, config.robot)
    plant.SetDefaultPositions(robot_model, np.asarray(config.robot_initial_position_rad))

    # Desired states: C++ Sine sources for the path parts, a constant for
    # the fixed ones; each part's state in world (msea_drake.humans.scene).
    obstacles = []
    initial_velocities = []
    for model, state_port, velocity in connect_human_motion(builder, plant, human, path):
        body = plant.GetBodyByName(model.name, model.model_instance)
        obstacles.append(
            SceneObstacle(
                name=model.name,
                model_instance=model.model_instance,
                body=body,
                geometry_ids=tuple(plant.GetCollisionGeometriesForBody(body)),
                state_output_port=state_port,
                body_region=model.part.body_region,
            )
        )
        initial_velocities.append((model.model_instance, velocity))

    return ArmScene(
        plant=plant,
        scene_graph=scene_graph,
        robot_model=robot_model,
        robot_actuation_input_port=plant.get_actuation_input_port(robot_model),
        robot_state_output_port=plant.get_state_output_port(robot_model),
        contact_results_output_port=plant.get_contact_results_output_port(),
        robot_geometry_ids=robot_geometry_ids,
        obstacles=tuple(obstacles),
        sensor_broadphase_distance_m=config.scene.sensor_broadphase_distance_m,
        human_table_contact=config.scene.human_table_contact,
        table_geometry_ids=table_geometry_ids,
        initial_velocities=tuple(initial_velocities),
    )


#: How deep (m) a part may start inside the table, and how far a resting part
#: may be from its top: 0.1 mm, far below the millimetres that matter (a
#: forearm 8 mm inside the table pushed it out with 886 N at t = 0).
TABLE_START_TOLERANCE_M = 1e-4


def check_human_table_start(
    config: ArmSceneConfig, plant: MultibodyPlant, scene_graph: SceneGraph, human, table_ids
) -> None:
    """Refuses a person that starts inside the table, or a resting part off it.

    The signed distance of each part to the table at t = 0 (the plant's
    default positions; SceneGraph's exact shapes) must be >= -tol, and that
    of a part that ``rests_on_table`` within +-tol (tol =
    ``TABLE_START_TOLERANCE_M``): a part that starts inside the table is
    pushed out at t = 0 with a force no robot caused, and a resting part
    that floats would hang on its hold.

    Raises:
        ValueError: naming the key that places the part
            (``human_parts[i].position_m``, or ``human_path`` for a part on
            the hand's path).
    """
    plant_context = plant.CreateDefaultContext()
    graph_context = scene_graph.CreateDefaultContext()
    scene_graph.get_source_pose_port(plant.get_source_id()).FixValue(
        graph_context, plant.get_geometry_pose_output_port().Eval(plant_context)
    )
    query = scene_graph.get_query_output_port().Eval(graph_context)
    for index, model in enumerate(human):
        part = model.part
        body = plant.GetBodyByName(model.name, model.model_instance)
        distance_m = min(
            query.ComputeSignedDistancePairClosestPoints(part_id, table_id).distance
            for part_id in plant.GetCollisionGeometriesForBody(body)
            for table_id in table_ids
        )
        if part.motion == "fixed":
            key = f"human_parts[{index}].position_m = {tuple(part.position_m)!r}"
        else:
            key = f"human_path (part {part.name!r} at t = 0)"
        if distance_m < -TABLE_START_TOLERANCE_M:
            raise ValueError(
                f"{key} is not allowed: the part starts {-distance_m:.4g} m inside the table "
                f"(at most {TABLE_START_TOLERANCE_M} m); lift it onto or above the table top"
            )
        if part.rests_on_table and distance_m > TABLE_START_TOLERANCE_M:
            raise ValueError(
                f"{key} is not allowed: the part rests_on_table but its lowest point is "
                f"{distance_m:.4g} m above the table (at most {TABLE_START_TOLERANCE_M} m); "
                "lower it onto the table top"
            )
