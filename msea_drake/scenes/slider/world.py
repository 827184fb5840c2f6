"""The physical scene of the paper's Section V in Drake: robot, obstacle, contact.

A 1-DOF robot (mass m_R on a prismatic joint along world x, eq. (1)) faces an
obstacle on its right that follows a prescribed path x_O(t) = offset -
amplitude sin(omega t + phase) (Section V: 2.5 - sin t). By default contact is Drake point
contact whose per-geometry stiffnesses k_R, k_O combine in series to the
paper's k_m (eq. (3)), so the force on the robot is F_I = -k_m (x_R - x_O)
while x_R > x_O and 0 otherwise (eq. (2), with the obstacle pushing back).
With ``contact_model="hydroelastic"`` (or "hydroelastic_with_fallback") the
robot's front is a rigid flat face of area A pressed into a compliant
hydroelastic obstacle; its modulus E = k_m h / A (h: the obstacle's half
thickness) gives the same k_m for a flat contact.

``add_slider_scene(builder, config)`` adds a MultibodyPlant + SceneGraph, the
models (parsed from ``urdf/slider_robot.urdf`` and ``urdf/obstacle.urdf``
after the config's mass, effort and PD numbers are written into them; the
collision geometry and its contact properties are registered in code with
``ProximityProperties``), each obstacle's path source, the reference x_V(t),
finalizes the plant and returns a ``SliderScene``: the slider implementation
of a scene (``msea_drake.diagrams.msea_stack``). Extra obstacles (``extra_obstacles``)
approach from the right too, so every contact axis is u = +x and the
projection is the identity (m_u = m_R, F_m,u = F_m); obstacles do not
collide with one another. Ports:

- ``robot_actuation_input_port``: the force F_C on the robot (N, along +x),
  clamped by the plant to the effort limit F_m.
- ``interaction_force_output_port``: F_I (N, along +x: negative when the
  obstacle pushes the robot back). It is the plant's generalized contact force
  on the robot's single DOF. The plant runs with *unsampled* output ports
  (not the MultibodyPlantConfig default), so this is the contact force of the
  step about to be taken from the current state and actuation; Drake's
  implicit contact model makes it k_m times the penetration at the end of
  that step (measured: 4e-11 relative in steady contact; during an impact the
  dissipation term, see ``contact_dissipation_s_per_m``, and the step in
  which contact begins or ends add <= 0.3 % of the peak). Unsampled ports
  also let a Python controller run once per step: with sampled ports the
  plant's discrete update invalidated the controller's cached force, which
  was then computed twice (measured: 4 pi s MSEA run 2.14 s -> 1.83 s, the
  C++ PID baseline 0.94 s -> 0.79 s).
- ``robot_state_output_port``: [x_R (m), xdot_R (m/s)].
- ``obstacle_state_output_port``: [x_O (m), xdot_O (m/s)] in world
  coordinates (the obstacle's joint coordinate is shifted, see below).

Deviations from a literal model, with reasons:

- Drake has no kinematic bodies: the obstacle is a body on its own prismatic
  joint, driven by the plant's implicit PD (gains 1e7 N/m, 1e4 N s/m) toward
  the path. Measured tracking error: 5e-10 m when free, |F_I| / p in contact
  (4.7e-6 m at 47 N); obstacle mass 1, 5 or 50 kg changes it by < 3e-6 m.
  The plant's velocity is the step average, so xdot_O differs from the
  path's exact derivative by up to |xddot_O| dt / 2 (0.5 mm/s).
- The PD acts in the discrete step from t_n to t_{n+1} with the desired state
  read at t_n, so the body would lag the path by one step (1 mm at 1 m/s).
  The path source therefore outputs the path one plant step ahead.
- The obstacle joint coordinate is q_O = x_O - x_ref with x_ref = the path
  offset: with a large |q_O| at rest the PD impulse's rounding noise stays
  above the SAP-family solvers' absolute tolerance and they fail to converge
  when the obstacle is still (see urdf/obstacle.urdf).
- Drake 1.51 has no default joint velocity, so a default Context starts the
  obstacle at rest; ``SliderScene.set_initial_state`` sets xdot_O(0) (and
  xdot_R(0)) from the config. Skipping it costs a ~0.2 mm transient at t=0.

This module builds the scene (``add_slider_scene``, ``SliderScene``); its
parts are modules of their own, whose names it re-exports: the
configuration and collision sizes (``msea_drake.scenes.slider.world_config``)
and the URDFs (``urdf_models``).
"""

import dataclasses
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    CollisionFilterDeclaration,
    GeometryId,
    GeometrySet,
    ProximityProperties,
    SceneGraph,
    Sphere,
)
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import ModelInstanceIndex, PrismaticJoint, RigidBody
from pydrake.systems.framework import Context, DiagramBuilder, InputPort, OutputPort, System
from pydrake.systems.primitives import Adder, AffineSystem, ConstantVectorSource, Multiplexer, Sine

from msea_drake.core.axis import AXIS_FIELDS, AXIS_SIZE
from msea_drake.core.contact import (
    hydroelastic_modulus_Pa,
    series_stiffness_N_per_m,
    split_contact_stiffness_N_per_m,
)
from msea_drake.core.sinusoid import Sinusoid
from msea_drake.diagrams.scene_types import SceneObstacle
from msea_drake.diagrams.sources import add_sinusoid_state, static_affine
from msea_drake.scenes.slider.urdf_models import (
    DEFAULT_URDF_DIRECTORY,
    OBSTACLE_URDF_FILENAME,
    ROBOT_URDF_FILENAME,
    obstacle_urdf_text,
    robot_urdf_text,
)
from msea_drake.scenes.slider.world_config import (
    MAX_CLEAN_PENETRATION_M,
    OBSTACLE_CUBE_EDGE_M,
    ROBOT_BOX_EDGE_M,
    ROBOT_SPHERE_RADIUS_M,
    SliderObstacle,
    SliderSceneConfig,
)
from msea_drake.systems.obstacle_path import ObstaclePath, ObstaclePathSource

__all__ = [
    "DEFAULT_URDF_DIRECTORY",
    "MAX_CLEAN_PENETRATION_M",
    "OBSTACLE_CUBE_EDGE_M",
    "OBSTACLE_URDF_FILENAME",
    "ROBOT_BOX_EDGE_M",
    "ROBOT_SPHERE_RADIUS_M",
    "ROBOT_URDF_FILENAME",
    "SliderObstacle",
    "SliderScene",
    "SliderSceneConfig",
    "add_slider_scene",
    "obstacle_urdf_text",
    "robot_urdf_text",
    "series_stiffness_N_per_m",
    "split_contact_stiffness_N_per_m",
]


@dataclasses.dataclass(frozen=True)
class SliderScene:
    """Handles to the scene that ``add_slider_scene`` built (a ``Scene``).

    Attributes:
        config: The configuration used.
        plant: The finalized MultibodyPlant.
        scene_graph: Its SceneGraph.
        robot_model: Robot model instance.
        obstacle_model: First obstacle's model instance.
        robot_joint: Robot prismatic joint (position = x_R).
        obstacle_joint: First obstacle's prismatic joint (x_O - x_ref).
        robot_body: Robot body.
        obstacle_body: First obstacle's body.
        robot_geometry_id: Robot collision geometry (sphere, or a box with
            hydroelastic contact).
        obstacle_geometry_id: First obstacle's collision geometry (cube).
        obstacle_source: The system driving the first obstacle (its output
            is the desired joint state): C++ systems for a Sinusoid path, an
            ObstaclePathSource for any other path.
        obstacle_joint_reference_m: x_ref (m) of the first obstacle.
        robot_contact_stiffness_N_per_m: k_R (N/m).
        obstacle_contact_stiffness_N_per_m: k_O (N/m).
        robot_actuation_input_port: F_C (N, along +x), clamped to +-F_m.
        interaction_force_output_port: F_I (N, along +x), eq. (2).
        robot_state_output_port: [x_R (m), xdot_R (m/s)].
        obstacle_state_output_port: [x_O (m), xdot_O (m/s)] of the first
            obstacle in world x.
        contact_results_output_port: the plant's ContactResults.
        reference_output_port: x_V(t) (m).
        robot_geometry_ids: (robot_geometry_id,).
        obstacles: every obstacle (SceneObstacle; state ports in world x).
        obstacle_joints: every obstacle's joint, the first one first.
        obstacle_sources: every obstacle's path source.
        obstacle_paths: every obstacle's path x_O(t) (m), the first one first.
        obstacle_joint_references_m: every obstacle's x_ref (m).
        hydroelastic_modulus_Pa: the obstacles' E (Pa), or None with point
            contact.
    """

    config: SliderSceneConfig
    plant: MultibodyPlant
    scene_graph: SceneGraph
    robot_model: ModelInstanceIndex
    obstacle_model: ModelInstanceIndex
    robot_joint: PrismaticJoint
    obstacle_joint: PrismaticJoint
    robot_body: RigidBody
    obstacle_body: RigidBody
    robot_geometry_id: GeometryId
    obstacle_geometry_id: GeometryId
    obstacle_source: System
    obstacle_joint_reference_m: float
    robot_contact_stiffness_N_per_m: float
    obstacle_contact_stiffness_N_per_m: float
    robot_actuation_input_port: InputPort
    interaction_force_output_port: OutputPort
    robot_state_output_port: OutputPort
    obstacle_state_output_port: OutputPort
    contact_results_output_port: OutputPort
    reference_output_port: OutputPort
    robot_geometry_ids: tuple
    obstacles: tuple
    obstacle_joints: tuple
    obstacle_sources: tuple
    obstacle_paths: tuple
    obstacle_joint_references_m: tuple
    hydroelastic_modulus_Pa: float | None

    def set_initial_state(self, root_context: Context) -> None:
        """Writes the config's initial state into a diagram Context.

        Positions already are the plant defaults; this also sets the
        velocities xdot_R(0) from the config and xdot_O(0) from the paths,
        which a default Context lacks (Drake 1.51 has no default joint
        velocity). Call it on every fresh Context before
        ``Simulator.Initialize``.

        Args:
            root_context: The Context of the Diagram containing the plant.
        """
        plant_context = self.plant.GetMyMutableContextFromRoot(root_context)
        self.robot_joint.set_translation(plant_context, self.config.robot_initial_position_m)
        self.robot_joint.set_translation_rate(
            plant_context, self.config.robot_initial_velocity_m_per_s
        )
        for joint, path, reference_m in zip(
            self.obstacle_joints,
            self.obstacle_paths,
            self.obstacle_joint_references_m,
            strict=True,
        ):
            joint.set_translation(plant_context, path.position_m(0.0) - reference_m)
            joint.set_translation_rate(plant_context, path.velocity_m_per_s(0.0))

    def robot_position_m(self, root_context: Context) -> float:
        """x_R (m) in a diagram Context."""
        plant_context = self.plant.GetMyContextFromRoot(root_context)
        return self.robot_joint.get_translation(plant_context)

    def obstacle_position_m(self, root_context: Context, index: int = 0) -> float:
        """x_O (m) of obstacle ``index``, its left face, in a diagram Context."""
        plant_context = self.plant.GetMyContextFromRoot(root_context)
        joint = self.obstacle_joints[index]
        return joint.get_translation(plant_context) + self.obstacle_joint_references_m[index]

    def add_contact_axes(self, builder: DiagramBuilder, range_sensor=None) -> OutputPort:
        """The identity projection: every row is [m_R, F_m, x_R, xdot_R, x_V].

        A stateless affine map of the robot state and the reference (C++,
        no Python call per tick). ``range_sensor`` is not needed on the slider.
        """
        count = len(self.obstacles)
        mux = builder.AddNamedSystem("robot_state_and_reference", Multiplexer([2, 1]))
        builder.Connect(self.robot_state_output_port, mux.get_input_port(0))
        builder.Connect(self.reference_output_port, mux.get_input_port(1))
        D = np.zeros((AXIS_SIZE * count, 3))
        y0 = np.zeros(AXIS_SIZE * count)
        for row in range(count):
            base = AXIS_SIZE * row
            y0[base + AXIS_FIELDS.index("effective_mass_kg")] = self.config.robot_mass_kg
            y0[base + AXIS_FIELDS.index("max_force_N")] = self.config.max_force_N
            D[base + AXIS_FIELDS.index("position_m"), 0] = 1.0
            D[base + AXIS_FIELDS.index("velocity_m_per_s"), 1] = 1.0
            D[base + AXIS_FIELDS.index("reference_position_m"), 2] = 1.0
        axes = builder.AddNamedSystem("contact_axes", static_affine(D, y0))
        builder.Connect(mux.get_output_port(), axes.get_input_port())
        return axes.get_output_port()

    def add_approach_acceleration(self, builder: DiagramBuilder, controller) -> OutputPort:
        """xddot_R = (F_C + F_I) / m_R (eq. 1) along every axis (C++ affine map).

        F_C is the force the controller has held since its last tick, F_I the
        contact force of the step about to be taken.
        """
        count = len(self.obstacles)
        mux = builder.AddNamedSystem("control_and_interaction_force", Multiplexer([1, 1]))
        builder.Connect(controller.GetOutputPort("applied_force_N"), mux.get_input_port(0))
        builder.Connect(self.interaction_force_output_port, mux.get_input_port(1))
        inverse_mass = 1.0 / self.config.robot_mass_kg
        acceleration = builder.AddNamedSystem(
            "approach_acceleration",
            static_affine(np.full((count, 2), inverse_mass), np.zeros(count)),
        )
        builder.Connect(mux.get_output_port(), acceleration.get_input_port())
        return acceleration.get_output_port()

    @property
    def actuator_force_limit_N(self) -> float:
        """F_m (N): the robot actuator's effort limit in the plant.

        The URDF's ``effort``, written from ``config.max_force_N``; the
        plant clamps the actuation to it, and ``add_msea_stack`` makes the
        controller clamp its force to it too (``TankImpedanceController``'s
        ``max_force_N``), whatever F_m,u reaches the controller.
        """
        (index,) = self.plant.GetJointActuatorIndices(self.robot_model)
        return float(self.plant.get_joint_actuator(index).effort_limit())

    def connect_actuation(self, builder: DiagramBuilder, controller, fsm=None) -> None:
        """The force along u = +x is the actuation itself (``fsm`` unused)."""
        builder.Connect(controller.GetOutputPort("force_N"), self.robot_actuation_input_port)


def _proximity_properties(
    config: SliderSceneConfig, point_stiffness_N_per_m: float, hydroelastic: str | None
) -> ProximityProperties:
    """Contact properties of one geometry.

    Point contact: Drake combines the per-geometry stiffnesses in series,
    eq. (3). Dissipation: Hunt-Crossley d for "lagged"/"similar" (Drake
    combines d_R, d_O as (k_O d_R + k_R d_O)/(k_R + k_O), so d on both is
    d), and half of SAP's relaxation time on each (Drake adds them).
    Frictionless, as the paper's 1-DOF model.
    """
    properties = ProximityProperties()
    AddContactMaterial(
        dissipation=config.contact_dissipation_s_per_m,
        point_stiffness=point_stiffness_N_per_m,
        friction=CoulombFriction(0.0, 0.0),
        properties=properties,
    )
    properties.AddProperty("material", "relaxation_time", 0.5 * config.contact_relaxation_time_s)
    if hydroelastic == "rigid":
        AddRigidHydroelasticProperties(properties=properties)
    elif hydroelastic is not None:
        AddCompliantHydroelasticProperties(
            resolution_hint=OBSTACLE_CUBE_EDGE_M,
            hydroelastic_modulus=float(hydroelastic),
            properties=properties,
        )
    return properties


def add_slider_scene(
    builder: DiagramBuilder,
    config: SliderSceneConfig | None = None,
    *,
    obstacle_path: ObstaclePath | None = None,
    urdf_directory: Path = DEFAULT_URDF_DIRECTORY,
) -> SliderScene:
    """Adds the Section V scene to a DiagramBuilder and finalizes the plant.

    The robot's actuation input port is left unconnected (the caller connects
    its controller, e.g. with ``SliderScene.connect_actuation``); each
    obstacle's desired-state port is connected to its path source (C++
    systems for a Sinusoid, an ``ObstaclePathSource`` for any other path).

    Args:
        builder: The builder to add to.
        config: Scene parameters (default: the paper's).
        obstacle_path: Optional path x_O(t) replacing the first obstacle's
            sinusoid (any object with ``position_m(t)`` and
            ``velocity_m_per_s(t)``). The joint reference x_ref stays
            ``config.obstacle_path.offset_m``: keep the obstacle's resting
            positions near it (see module docstring).
        urdf_directory: Folder holding the two URDFs.

    Returns:
        The scene's handles and ports.
    """
    if config is None:
        config = SliderSceneConfig()
    paths = list(config.obstacle_paths)
    if obstacle_path is not None:
        paths[0] = obstacle_path
    plant_config = MultibodyPlantConfig(
        time_step=config.plant_time_step_s,
        contact_model=config.contact_model,
        discrete_contact_approximation=config.discrete_contact_approximation,
        # See the module docstring (F_I, and one controller evaluation a step).
        use_sampled_output_ports=False,
    )
    plant, scene_graph = AddMultibodyPlant(plant_config, builder)
    parser = Parser(plant)
    (robot_model,) = parser.AddModelsFromString(robot_urdf_text(config, urdf_directory), "urdf")
    obstacle_models = [
        parser.AddModelsFromString(obstacle_urdf_text(config, urdf_directory, index=i), "urdf")[0]
        for i in range(len(paths))
    ]
    robot_joint = plant.GetJointByName("robot_x", robot_model)
    robot_joint.set_default_translation(config.robot_initial_position_m)
    robot_body = plant.GetBodyByName("robot_body", robot_model)
    obstacle_joints = [plant.GetJointByName("obstacle_x", model) for model in obstacle_models]
    obstacle_bodies = [plant.GetBodyByName("obstacle_body", model) for model in obstacle_models]
    references_m = [path.offset_m for path in config.obstacle_paths]
    for joint, path, reference_m in zip(obstacle_joints, paths, references_m, strict=True):
        joint.set_default_translation(path.position_m(0.0) - reference_m)

    # Collision geometry with its contact properties, in code.
    k_R, k_O = config.contact_stiffnesses_N_per_m()
    hydroelastic = config.contact_model != "point"
    modulus_Pa = None
    if hydroelastic:
        modulus_Pa = config.hydroelastic_modulus_Pa
        if modulus_Pa is None:
            modulus_Pa = hydroelastic_modulus_Pa(
                config.contact_stiffness_N_per_m,
                ROBOT_BOX_EDGE_M**2,
                0.5 * OBSTACLE_CUBE_EDGE_M,
            )
        robot_shape = Box(ROBOT_BOX_EDGE_M, ROBOT_BOX_EDGE_M, ROBOT_BOX_EDGE_M)
        robot_offset_m = -0.5 * ROBOT_BOX_EDGE_M
    else:
        robot_shape = Sphere(ROBOT_SPHERE_RADIUS_M)
        robot_offset_m = -ROBOT_SPHERE_RADIUS_M
    robot_geometry_id = plant.RegisterCollisionGeometry(
        robot_body,
        RigidTransform([robot_offset_m, 0.0, 0.0]),
        robot_shape,
        "robot_collision",
        _proximity_properties(config, k_R, "rigid" if hydroelastic else None),
    )
    obstacle_geometry_ids = [
        plant.RegisterCollisionGeometry(
            body,
            RigidTransform([0.5 * OBSTACLE_CUBE_EDGE_M, 0.0, 0.0]),
            Box(OBSTACLE_CUBE_EDGE_M, OBSTACLE_CUBE_EDGE_M, OBSTACLE_CUBE_EDGE_M),
            "obstacle_collision",
            _proximity_properties(config, k_O, repr(modulus_Pa) if hydroelastic else None),
        )
        for body in obstacle_bodies
    ]
    if len(obstacle_geometry_ids) > 1:
        # Obstacles pass through one another: only robot-obstacle contact.
        scene_graph.collision_filter_manager().Apply(
            CollisionFilterDeclaration().ExcludeWithin(GeometrySet(obstacle_geometry_ids))
        )
    plant.Finalize()

    sources = []
    states = []
    for i, (model, path, reference_m) in enumerate(
        zip(obstacle_models, paths, references_m, strict=True)
    ):
        suffix = "" if i == 0 else f"_{i}"
        if isinstance(path, Sinusoid):
            source = _add_sinusoid_path_source(
                builder, path, config.plant_time_step_s, reference_m, suffix
            )
        else:
            source = builder.AddNamedSystem(
                f"obstacle_path_source{suffix}",
                ObstaclePathSource(
                    path,
                    lookahead_s=config.plant_time_step_s,
                    joint_reference_position_m=reference_m,
                ),
            )
        builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(model))
        # [q_O, qdot_O] -> [x_O, xdot_O]: a stateless affine map (C++, cheap).
        in_world = builder.AddNamedSystem(
            f"obstacle_state_in_world{suffix}",
            static_affine(np.eye(2), np.array([reference_m, 0.0])),
        )
        builder.Connect(plant.get_state_output_port(model), in_world.get_input_port())
        sources.append(source)
        states.append(in_world.get_output_port())

    obstacles = tuple(
        SceneObstacle(
            name=plant.GetModelInstanceName(model),
            model_instance=model,
            body=body,
            geometry_ids=(geometry_id,),
            state_output_port=state,
        )
        for model, body, geometry_id, state in zip(
            obstacle_models, obstacle_bodies, obstacle_geometry_ids, states, strict=True
        )
    )
    return SliderScene(
        config=config,
        plant=plant,
        scene_graph=scene_graph,
        robot_model=robot_model,
        obstacle_model=obstacle_models[0],
        robot_joint=robot_joint,
        obstacle_joint=obstacle_joints[0],
        robot_body=robot_body,
        obstacle_body=obstacle_bodies[0],
        robot_geometry_id=robot_geometry_id,
        obstacle_geometry_id=obstacle_geometry_ids[0],
        obstacle_source=sources[0],
        obstacle_joint_reference_m=references_m[0],
        robot_contact_stiffness_N_per_m=k_R,
        obstacle_contact_stiffness_N_per_m=k_O,
        robot_actuation_input_port=plant.get_actuation_input_port(robot_model),
        interaction_force_output_port=plant.get_generalized_contact_forces_output_port(robot_model),
        robot_state_output_port=plant.get_state_output_port(robot_model),
        obstacle_state_output_port=states[0],
        contact_results_output_port=plant.get_contact_results_output_port(),
        reference_output_port=_add_reference(builder, config.reference),
        robot_geometry_ids=(robot_geometry_id,),
        obstacles=obstacles,
        obstacle_joints=tuple(obstacle_joints),
        obstacle_sources=tuple(sources),
        obstacle_paths=tuple(paths),
        obstacle_joint_references_m=tuple(references_m),
        hydroelastic_modulus_Pa=modulus_Pa,
    )


def _add_sinusoid_path_source(
    builder: DiagramBuilder,
    path: Sinusoid,
    lookahead_s: float,
    joint_reference_position_m: float,
    suffix: str,
) -> AffineSystem:
    """The desired obstacle joint state of a sinusoidal path, from C++ systems.

    The same output as ``ObstaclePathSource`` (the path one plant step ahead,
    minus the joint reference) without a Python call per step: Drake's Sine
    gives A sin(w t + phase + w lookahead) and its derivative, an affine map
    adds the offset. A Python source cost about 12 % of the C++-controlled
    slider diagram.

    Returns:
        The affine system whose output is [q_O,d (m), qdot_O,d (m/s)].
    """
    omega = path.angular_frequency_rad_per_s
    return add_sinusoid_state(
        builder,
        f"obstacle_path_source{suffix}",
        path.amplitude_m,
        omega,
        path.phase_rad + omega * lookahead_s,
        offset=[path.offset_m - joint_reference_position_m],
    )


def _add_reference(builder: DiagramBuilder, reference: Sinusoid) -> OutputPort:
    """x_V(t) = offset + A sin(w t + phase) from Drake's C++ Sine (fast)."""
    sine = builder.AddNamedSystem(
        "reference_sine",
        Sine(
            amplitude=reference.amplitude_m,
            frequency=reference.angular_frequency_rad_per_s,
            phase=reference.phase_rad,
            size=1,
        ),
    )
    offset = builder.AddNamedSystem("reference_offset", ConstantVectorSource([reference.offset_m]))
    adder = builder.AddNamedSystem("reference_position_m", Adder(2, 1))
    builder.Connect(sine.get_output_port(0), adder.get_input_port(0))
    builder.Connect(offset.get_output_port(), adder.get_input_port(1))
    return adder.get_output_port()
