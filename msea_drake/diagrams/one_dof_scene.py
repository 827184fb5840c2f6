"""The physical scene of the paper's Section V in Drake: robot, obstacle, contact.

A 1-DOF robot (mass m_R on a prismatic joint along world x, eq. (1)) faces an
obstacle on its right that follows a prescribed path x_O(t) = offset -
amplitude sin(omega t + phase) (Section V: 2.5 - sin t). Contact is Drake point
contact whose per-geometry stiffnesses k_R, k_O combine in series to the
paper's k_m (eq. (3)), so the force on the robot is F_I = -k_m (x_R - x_O)
while x_R > x_O and 0 otherwise (eq. (2), with the obstacle pushing back).

``add_one_dof_scene(builder, config)`` adds a MultibodyPlant + SceneGraph, the
two models (parsed from ``urdf/one_dof_robot.urdf`` and ``urdf/obstacle.urdf``
after the config's numbers are written into them), the obstacle's path source,
finalizes the plant and returns a ``OneDofScene`` with the handles and ports a
controller diagram needs:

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
  obstacle at rest; ``OneDofScene.set_initial_state`` sets xdot_O(0) (and
  xdot_R(0)) from the config. Skipping it costs a ~0.2 mm transient at t=0.
"""

import dataclasses
import math
import xml.etree.ElementTree as ElementTree
from pathlib import Path
from typing import Protocol

import numpy as np
from pydrake.geometry import GeometryId, SceneGraph
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import ModelInstanceIndex, PrismaticJoint, RigidBody
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiagramBuilder,
    InputPort,
    LeafSystem,
    OutputPort,
)
from pydrake.systems.primitives import AffineSystem

from msea_drake.core.sinusoid import Sinusoid
from msea_drake.core.validation import (
    require_choice,
    require_finite,
    require_non_negative,
    require_positive,
)

#: Folder holding the default URDFs (the repository's ``urdf/``).
DEFAULT_URDF_DIRECTORY = Path(__file__).resolve().parents[2] / "urdf"
ROBOT_URDF_FILENAME = "one_dof_robot.urdf"
OBSTACLE_URDF_FILENAME = "obstacle.urdf"

#: Radius of the robot's collision sphere (m), centred at x_R - r.
ROBOT_SPHERE_RADIUS_M = 0.5
#: Edge of the obstacle's collision cube (m), its left face at x_O.
OBSTACLE_CUBE_EDGE_M = 1.0
#: Penetration (m) up to which the contact stays a clean x-direction contact
#: with depth exactly x_R - x_O: the sphere centre must stay nearer the cube's
#: left face than any other face.
MAX_CLEAN_PENETRATION_M = ROBOT_SPHERE_RADIUS_M + 0.5 * OBSTACLE_CUBE_EDGE_M

DISCRETE_CONTACT_APPROXIMATIONS = ("lagged", "similar", "sap")

_DRAKE_NAMESPACE = "http://drake.mit.edu"
ElementTree.register_namespace("drake", _DRAKE_NAMESPACE)


def _drake_tag(name: str) -> str:
    return f"{{{_DRAKE_NAMESPACE}}}{name}"


def series_stiffness_N_per_m(
    robot_stiffness_N_per_m: float, obstacle_stiffness_N_per_m: float
) -> float:
    """Aggregated material stiffness of two springs in series, eq. (3).

    Args:
        robot_stiffness_N_per_m: k_R (N/m), > 0.
        obstacle_stiffness_N_per_m: k_O (N/m), > 0.

    Returns:
        k_m = (1/k_R + 1/k_O)^-1 (N/m).
    """
    k_R = require_positive("robot_stiffness_N_per_m", robot_stiffness_N_per_m)
    k_O = require_positive("obstacle_stiffness_N_per_m", obstacle_stiffness_N_per_m)
    return k_R * k_O / (k_R + k_O)


def split_contact_stiffness_N_per_m(
    contact_stiffness_N_per_m: float, robot_to_obstacle_ratio: float = 1.0
) -> tuple[float, float]:
    """Per-body stiffnesses k_R, k_O whose series combination (eq. (3)) is k_m.

    With rho = k_R / k_O: k_R = k_m (1 + rho), k_O = k_m (1 + 1/rho).

    Args:
        contact_stiffness_N_per_m: k_m (N/m), > 0.
        robot_to_obstacle_ratio: rho = k_R / k_O (dimensionless), > 0.

    Returns:
        (k_R, k_O) in N/m.
    """
    k_m = require_positive("contact_stiffness_N_per_m", contact_stiffness_N_per_m)
    rho = require_positive("robot_to_obstacle_ratio", robot_to_obstacle_ratio)
    return k_m * (1.0 + rho), k_m * (1.0 + 1.0 / rho)


class ObstaclePath(Protocol):
    """A prescribed obstacle path x_O(t) with its exact derivative."""

    def position_m(self, time_s: float) -> float:
        """x_O(t) (m), the x of the obstacle's left face."""
        ...

    def velocity_m_per_s(self, time_s: float) -> float:
        """xdot_O(t) (m/s)."""
        ...


@dataclasses.dataclass(frozen=True)
class OneDofSceneConfig:
    """Parameters of the Section V scene (defaults: the paper's numbers).

    Attributes:
        robot_mass_kg: m_R (kg), eq. (1).
        max_force_N: F_m (N), the robot actuator's effort limit; the discrete
            plant clamps the actuation input to +-F_m.
        contact_stiffness_N_per_m: k_m (N/m), eqs. (2)-(3).
        robot_to_obstacle_stiffness_ratio: k_R / k_O; k_R and k_O are chosen
            so that their series combination (eq. (3)) is exactly k_m.
        contact_dissipation_s_per_m: Hunt-Crossley dissipation d (s/m) used by
            the "lagged" and "similar" approximations, written on both
            geometries so the combined value is d. The force becomes
            k delta (1 + d deltadot): the default 1e-3 s/m changes it by 0.3 %
            at 3 m/s approach speed and not at all at the force peak
            (deltadot = 0). The paper's eq. (2) has none; the solver converged
            in every case tried with 0 too, but Drake advises some.
        contact_relaxation_time_s: SAP's dissipation time scale tau (s), used
            only by "sap" (force k (delta + tau deltadot)); half is written on
            each geometry because Drake adds them.
        discrete_contact_approximation: "lagged" (default), "similar" or "sap".
        plant_time_step_s: Discrete plant period (s).
        robot_initial_position_m: x_R(0) (m).
        robot_initial_velocity_m_per_s: xdot_R(0) (m/s), applied by
            ``OneDofScene.set_initial_state``.
        obstacle_mass_kg: m_O (kg); barely matters under the stiff PD.
        obstacle_path: x_O(t) (Section V: 2.5 - sin t); its offset is also
            the obstacle joint's reference x_ref (q_O = x_O - x_ref).
        obstacle_position_gain_N_per_m: Obstacle PD proportional gain (N/m).
        obstacle_velocity_gain_N_s_per_m: Obstacle PD derivative gain (N s/m).
    """

    robot_mass_kg: float = 1.0
    max_force_N: float = 100.0
    contact_stiffness_N_per_m: float = 100.0
    robot_to_obstacle_stiffness_ratio: float = 1.0
    contact_dissipation_s_per_m: float = 1e-3
    contact_relaxation_time_s: float = 1e-4
    discrete_contact_approximation: str = "lagged"
    plant_time_step_s: float = 1e-3
    robot_initial_position_m: float = 0.0
    robot_initial_velocity_m_per_s: float = 0.0
    obstacle_mass_kg: float = 5.0
    obstacle_path: Sinusoid = Sinusoid(offset_m=2.5, amplitude_m=-1.0)
    obstacle_position_gain_N_per_m: float = 1e7
    obstacle_velocity_gain_N_s_per_m: float = 1e4

    def __post_init__(self) -> None:
        require_positive("robot_mass_kg", self.robot_mass_kg)
        require_positive("max_force_N", self.max_force_N)
        require_positive("contact_stiffness_N_per_m", self.contact_stiffness_N_per_m)
        require_positive(
            "robot_to_obstacle_stiffness_ratio",
            self.robot_to_obstacle_stiffness_ratio,
        )
        require_non_negative("contact_dissipation_s_per_m", self.contact_dissipation_s_per_m)
        require_non_negative("contact_relaxation_time_s", self.contact_relaxation_time_s)
        require_choice(
            "discrete_contact_approximation",
            self.discrete_contact_approximation,
            DISCRETE_CONTACT_APPROXIMATIONS,
        )
        require_positive("plant_time_step_s", self.plant_time_step_s)
        require_finite("robot_initial_position_m", self.robot_initial_position_m)
        require_finite("robot_initial_velocity_m_per_s", self.robot_initial_velocity_m_per_s)
        require_positive("obstacle_mass_kg", self.obstacle_mass_kg)
        require_positive("obstacle_position_gain_N_per_m", self.obstacle_position_gain_N_per_m)
        require_positive("obstacle_velocity_gain_N_s_per_m", self.obstacle_velocity_gain_N_s_per_m)
        if not isinstance(self.obstacle_path, Sinusoid):
            raise ValueError(
                f"obstacle_path = {self.obstacle_path!r} is not allowed: it must be a Sinusoid"
            )
        path = self.obstacle_path
        initial_gap_m = path.position_m(0.0) - self.robot_initial_position_m
        if initial_gap_m <= -MAX_CLEAN_PENETRATION_M:
            raise ValueError(
                f"robot_initial_position_m = {self.robot_initial_position_m!r} is "
                f"out of range: it must be < x_O(0) + {MAX_CLEAN_PENETRATION_M} = "
                f"{path.position_m(0.0) + MAX_CLEAN_PENETRATION_M!r} (deeper "
                "initial penetration is not a clean x-direction contact)"
            )

    def contact_stiffnesses_N_per_m(self) -> tuple[float, float]:
        """(k_R, k_O) in N/m whose series combination is k_m (eq. (3))."""
        return split_contact_stiffness_N_per_m(
            self.contact_stiffness_N_per_m, self.robot_to_obstacle_stiffness_ratio
        )


class ObstaclePathSource(LeafSystem):
    """Desired obstacle joint state for the plant's implicit PD.

    Output port ``desired_state``: [q_O,d (m), qdot_O,d (m/s)] =
    [x_O(t + lookahead) - x_ref, xdot_O(t + lookahead)], computed analytically
    from the path. The lookahead (one plant step) compensates the discrete PD,
    which drives the state at t_{n+1} toward the desired value read at t_n.
    """

    def __init__(
        self,
        path: ObstaclePath,
        lookahead_s: float,
        joint_reference_position_m: float,
    ) -> None:
        """Builds the source.

        Args:
            path: The prescribed path x_O(t).
            lookahead_s: Time (s) the output leads the path, >= 0 (use the
                plant time step).
            joint_reference_position_m: x_ref (m), with q_O = x_O - x_ref.

        Raises:
            ValueError: If a parameter is out of range or the path is not
                finite at t = 0.
        """
        super().__init__()
        self._path = path
        self._lookahead_s = require_non_negative("lookahead_s", lookahead_s)
        self._reference_m = require_finite("joint_reference_position_m", joint_reference_position_m)
        require_finite("path.position_m(0)", path.position_m(0.0))
        require_finite("path.velocity_m_per_s(0)", path.velocity_m_per_s(0.0))
        self.DeclareVectorOutputPort(
            "desired_state",
            2,
            self._calc_desired_state,
            prerequisites_of_calc={self.time_ticket()},
        )

    @property
    def path(self) -> ObstaclePath:
        """The prescribed path x_O(t)."""
        return self._path

    def _calc_desired_state(self, context: Context, output: BasicVector) -> None:
        time_s = context.get_time() + self._lookahead_s
        position_m = float(self._path.position_m(time_s))
        velocity_m_per_s = float(self._path.velocity_m_per_s(time_s))
        if not (math.isfinite(position_m) and math.isfinite(velocity_m_per_s)):
            # A non-finite target would make the plant's PD, hence the whole
            # simulation, NaN; that is a bug in the user's path, not a fault
            # to ride through.
            raise RuntimeError(
                f"obstacle path is not finite at t = {time_s!r} s: "
                f"x_O = {position_m!r}, xdot_O = {velocity_m_per_s!r}"
            )
        output.SetAtIndex(0, position_m - self._reference_m)
        output.SetAtIndex(1, velocity_m_per_s)


@dataclasses.dataclass(frozen=True)
class OneDofScene:
    """Handles to the scene that ``add_one_dof_scene`` built.

    Attributes:
        config: The configuration used.
        plant: The finalized MultibodyPlant.
        scene_graph: Its SceneGraph.
        robot_model: Robot model instance.
        obstacle_model: Obstacle model instance.
        robot_joint: Robot prismatic joint (position = x_R).
        obstacle_joint: Obstacle prismatic joint (position = x_O - x_ref).
        robot_body: Robot body.
        obstacle_body: Obstacle body.
        robot_geometry_id: Robot collision geometry (sphere).
        obstacle_geometry_id: Obstacle collision geometry (cube).
        obstacle_source: The ObstaclePathSource driving the obstacle PD.
        obstacle_joint_reference_m: x_ref (m).
        robot_contact_stiffness_N_per_m: k_R (N/m).
        obstacle_contact_stiffness_N_per_m: k_O (N/m).
        robot_actuation_input_port: F_C (N, along +x), clamped to +-F_m.
        interaction_force_output_port: F_I (N, along +x), eq. (2).
        robot_state_output_port: [x_R (m), xdot_R (m/s)].
        obstacle_state_output_port: [x_O (m), xdot_O (m/s)] in world x.
    """

    config: OneDofSceneConfig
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
    obstacle_source: ObstaclePathSource
    obstacle_joint_reference_m: float
    robot_contact_stiffness_N_per_m: float
    obstacle_contact_stiffness_N_per_m: float
    robot_actuation_input_port: InputPort
    interaction_force_output_port: OutputPort
    robot_state_output_port: OutputPort
    obstacle_state_output_port: OutputPort

    def set_initial_state(self, root_context: Context) -> None:
        """Writes the config's initial state into a diagram Context.

        Positions already are the plant defaults; this also sets the
        velocities xdot_R(0) from the config and xdot_O(0) from the path,
        which a default Context lacks (Drake 1.51 has no default joint
        velocity). Call it on every fresh Context before
        ``Simulator.Initialize``.

        Args:
            root_context: The Context of the Diagram containing the plant.
        """
        plant_context = self.plant.GetMyMutableContextFromRoot(root_context)
        path = self.obstacle_source.path
        self.robot_joint.set_translation(plant_context, self.config.robot_initial_position_m)
        self.robot_joint.set_translation_rate(
            plant_context, self.config.robot_initial_velocity_m_per_s
        )
        self.obstacle_joint.set_translation(
            plant_context, path.position_m(0.0) - self.obstacle_joint_reference_m
        )
        self.obstacle_joint.set_translation_rate(plant_context, path.velocity_m_per_s(0.0))

    def robot_position_m(self, root_context: Context) -> float:
        """x_R (m) in a diagram Context."""
        plant_context = self.plant.GetMyContextFromRoot(root_context)
        return self.robot_joint.get_translation(plant_context)

    def obstacle_position_m(self, root_context: Context) -> float:
        """x_O (m), the obstacle's left face, in a diagram Context."""
        plant_context = self.plant.GetMyContextFromRoot(root_context)
        return self.obstacle_joint.get_translation(plant_context) + self.obstacle_joint_reference_m


def _set_value(element: ElementTree.Element, path: str, value: float) -> None:
    found = element.find(path)
    if found is None:
        raise ValueError(f"URDF element {path!r} not found")
    found.set("value", repr(float(value)))


def _rewrite_body(
    root: ElementTree.Element,
    *,
    mass_kg: float,
    inertia_per_kg_m2: float,
    stiffness_N_per_m: float,
    dissipation_s_per_m: float,
    relaxation_time_s: float,
) -> None:
    inertial = root.find("link/inertial")
    if inertial is None:
        raise ValueError("URDF link/inertial not found")
    _set_value(inertial, "mass", mass_kg)
    inertia = inertial.find("inertia")
    if inertia is None:
        raise ValueError("URDF link/inertial/inertia not found")
    moment_kg_m2 = repr(mass_kg * inertia_per_kg_m2)
    for axis in ("ixx", "iyy", "izz"):
        inertia.set(axis, moment_kg_m2)
    properties = root.find(f"link/collision/{_drake_tag('proximity_properties')}")
    if properties is None:
        raise ValueError("URDF collision proximity properties not found")
    _set_value(properties, _drake_tag("point_contact_stiffness"), stiffness_N_per_m)
    _set_value(properties, _drake_tag("hunt_crossley_dissipation"), dissipation_s_per_m)
    _set_value(properties, _drake_tag("relaxation_time"), relaxation_time_s)
    _set_value(properties, _drake_tag("mu_dynamic"), 0.0)
    _set_value(properties, _drake_tag("mu_static"), 0.0)


def robot_urdf_text(
    config: OneDofSceneConfig, urdf_directory: Path = DEFAULT_URDF_DIRECTORY
) -> str:
    """The robot URDF with the config's numbers written in.

    Args:
        config: Scene parameters.
        urdf_directory: Folder holding ``one_dof_robot.urdf``.

    Returns:
        URDF text for ``Parser.AddModelsFromString(text, "urdf")``.
    """
    root = ElementTree.parse(urdf_directory / ROBOT_URDF_FILENAME).getroot()
    k_R, _ = config.contact_stiffnesses_N_per_m()
    _rewrite_body(
        root,
        mass_kg=config.robot_mass_kg,
        inertia_per_kg_m2=0.4 * ROBOT_SPHERE_RADIUS_M**2,
        stiffness_N_per_m=k_R,
        dissipation_s_per_m=config.contact_dissipation_s_per_m,
        relaxation_time_s=0.5 * config.contact_relaxation_time_s,
    )
    limit = root.find("joint/limit")
    if limit is None:
        raise ValueError("URDF robot joint/limit not found")
    limit.set("effort", repr(config.max_force_N))
    return ElementTree.tostring(root, encoding="unicode")


def obstacle_urdf_text(
    config: OneDofSceneConfig, urdf_directory: Path = DEFAULT_URDF_DIRECTORY
) -> str:
    """The obstacle URDF with the config's numbers written in.

    Args:
        config: Scene parameters.
        urdf_directory: Folder holding ``obstacle.urdf``.

    Returns:
        URDF text for ``Parser.AddModelsFromString(text, "urdf")``.
    """
    root = ElementTree.parse(urdf_directory / OBSTACLE_URDF_FILENAME).getroot()
    _, k_O = config.contact_stiffnesses_N_per_m()
    _rewrite_body(
        root,
        mass_kg=config.obstacle_mass_kg,
        inertia_per_kg_m2=OBSTACLE_CUBE_EDGE_M**2 / 6.0,
        stiffness_N_per_m=k_O,
        dissipation_s_per_m=config.contact_dissipation_s_per_m,
        relaxation_time_s=0.5 * config.contact_relaxation_time_s,
    )
    origin = root.find("joint/origin")
    if origin is None:
        raise ValueError("URDF obstacle joint/origin not found")
    origin.set("xyz", f"{config.obstacle_path.offset_m!r} 0 0")
    gains = root.find(f"transmission/actuator/{_drake_tag('controller_gains')}")
    if gains is None:
        raise ValueError("URDF obstacle drake:controller_gains not found")
    gains.set("p", repr(config.obstacle_position_gain_N_per_m))
    gains.set("d", repr(config.obstacle_velocity_gain_N_s_per_m))
    return ElementTree.tostring(root, encoding="unicode")


def add_one_dof_scene(
    builder: DiagramBuilder,
    config: OneDofSceneConfig | None = None,
    *,
    obstacle_path: ObstaclePath | None = None,
    urdf_directory: Path = DEFAULT_URDF_DIRECTORY,
) -> OneDofScene:
    """Adds the Section V scene to a DiagramBuilder and finalizes the plant.

    The robot's actuation input port is left unconnected (the caller connects
    its controller); the obstacle's desired-state port is connected to an
    ``ObstaclePathSource``.

    Args:
        builder: The builder to add to.
        config: Scene parameters (default: the paper's).
        obstacle_path: Optional path x_O(t) replacing the config's sinusoid
            (any object with ``position_m(t)`` and ``velocity_m_per_s(t)``).
            The joint reference x_ref stays ``config.obstacle_path.offset_m``: keep
            the obstacle's resting positions near it (see module docstring).
        urdf_directory: Folder holding the two URDFs.

    Returns:
        The scene's handles and ports.
    """
    if config is None:
        config = OneDofSceneConfig()
    path = config.obstacle_path if obstacle_path is None else obstacle_path
    plant_config = MultibodyPlantConfig(
        time_step=config.plant_time_step_s,
        contact_model="point",
        discrete_contact_approximation=config.discrete_contact_approximation,
        # See the module docstring (F_I, and one controller evaluation a step).
        use_sampled_output_ports=False,
    )
    plant, scene_graph = AddMultibodyPlant(plant_config, builder)
    parser = Parser(plant)
    (robot_model,) = parser.AddModelsFromString(robot_urdf_text(config, urdf_directory), "urdf")
    (obstacle_model,) = parser.AddModelsFromString(
        obstacle_urdf_text(config, urdf_directory), "urdf"
    )
    robot_joint = plant.GetJointByName("robot_x", robot_model)
    obstacle_joint = plant.GetJointByName("obstacle_x", obstacle_model)
    reference_m = config.obstacle_path.offset_m
    robot_joint.set_default_translation(config.robot_initial_position_m)
    obstacle_joint.set_default_translation(path.position_m(0.0) - reference_m)
    plant.Finalize()

    robot_body = plant.GetBodyByName("robot_body", robot_model)
    obstacle_body = plant.GetBodyByName("obstacle_body", obstacle_model)
    (robot_geometry_id,) = plant.GetCollisionGeometriesForBody(robot_body)
    (obstacle_geometry_id,) = plant.GetCollisionGeometriesForBody(obstacle_body)

    obstacle_source = builder.AddNamedSystem(
        "obstacle_path_source",
        ObstaclePathSource(
            path,
            lookahead_s=config.plant_time_step_s,
            joint_reference_position_m=reference_m,
        ),
    )
    builder.Connect(
        obstacle_source.get_output_port(),
        plant.get_desired_state_input_port(obstacle_model),
    )
    # [q_O, qdot_O] -> [x_O, xdot_O]: a stateless affine map (C++, cheap).
    obstacle_state_in_world = builder.AddNamedSystem(
        "obstacle_state_in_world",
        AffineSystem(
            A=np.zeros((0, 0)),
            B=np.zeros((0, 2)),
            f0=np.zeros(0),
            C=np.zeros((2, 0)),
            D=np.eye(2),
            y0=np.array([reference_m, 0.0]),
        ),
    )
    builder.Connect(
        plant.get_state_output_port(obstacle_model),
        obstacle_state_in_world.get_input_port(),
    )
    k_R, k_O = config.contact_stiffnesses_N_per_m()
    return OneDofScene(
        config=config,
        plant=plant,
        scene_graph=scene_graph,
        robot_model=robot_model,
        obstacle_model=obstacle_model,
        robot_joint=robot_joint,
        obstacle_joint=obstacle_joint,
        robot_body=robot_body,
        obstacle_body=obstacle_body,
        robot_geometry_id=robot_geometry_id,
        obstacle_geometry_id=obstacle_geometry_id,
        obstacle_source=obstacle_source,
        obstacle_joint_reference_m=reference_m,
        robot_contact_stiffness_N_per_m=k_R,
        obstacle_contact_stiffness_N_per_m=k_O,
        robot_actuation_input_port=plant.get_actuation_input_port(robot_model),
        interaction_force_output_port=plant.get_generalized_contact_forces_output_port(robot_model),
        robot_state_output_port=plant.get_state_output_port(robot_model),
        obstacle_state_output_port=obstacle_state_in_world.get_output_port(),
    )
