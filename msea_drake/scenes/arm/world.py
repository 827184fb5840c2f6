"""The 7-DOF arm scene: a Panda on a table, a human hand and forearm, contact.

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
"""

import dataclasses
import functools
import importlib.metadata
import math
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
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
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import Frame, ModelInstanceIndex
from pydrake.systems.framework import Context, DiagramBuilder, InputPort, OutputPort

from msea_drake.core.contact import CONTACT_MODELS, DISCRETE_CONTACT_APPROXIMATIONS
from msea_drake.core.iso15066 import BodyRegion, body_region
from msea_drake.core.validation import (
    require_choice,
    require_finite,
    require_in_range,
    require_non_negative,
    require_positive,
    require_vector,
)
from msea_drake.diagrams.scene_types import SceneObstacle
from msea_drake.humans.parts import HumanPart, validate_parts, validate_table_contact
from msea_drake.humans.scene import (
    HumanPathGeometry,
    add_human_models,
    connect_human_motion,
    human_contact_properties,
    human_point_stiffness_N_per_m,
)
from msea_drake.models import urdf_directory
from msea_drake.robots.model import (
    RobotModel,
    RobotModelConfig,
    add_robot_model,
    robot_model_info,
)

#: Folder holding the default URDFs (the repository's ``urdf/``).
DEFAULT_URDF_DIRECTORY = urdf_directory()
PANDA_URDF_FILENAME = "panda.urdf"

#: The default robot (``robot.model``), our own Panda; the figures below are
#: its published values, which the tests compare with what the model says.
PANDA_MODEL = RobotModelConfig().model
#: Franka's "ready" posture (rad): TCP at (0.307, 0, 0.487) m, pointing down.
PANDA_HOME_POSITION_RAD = RobotModelConfig().home_position_rad
#: Joint position limits (rad) of urdf/panda.urdf (Franka's published values).
PANDA_POSITION_LIMITS_RAD = (
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
)
#: Joint torque limits (N m) of urdf/panda.urdf.
PANDA_TORQUE_LIMITS_N_M = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
#: Links whose visuals ``mesh_visuals`` swaps for the real meshes.
PANDA_MESH_LINKS = (*(f"panda_link{index}" for index in range(8)), "panda_hand")

MESH_VISUAL_CHOICES = ("capsules", "meshes", "auto")

#: Distribution and folder of the optional real Panda meshes (``[meshes]`` extra).
_MESH_DISTRIBUTION = "example-robot-data"
_MESH_FOLDER = "cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/visual"
_DRAKE_NAMESPACE = "http://drake.mit.edu"


def default_plant_config() -> MultibodyPlantConfig:
    """The arm scene's plant settings (see :class:`ArmSceneConfig`)."""
    return MultibodyPlantConfig(
        time_step=1e-3,
        contact_model="hydroelastic_with_fallback",
        discrete_contact_approximation="lagged",
        use_sampled_output_ports=False,
    )


@dataclasses.dataclass(frozen=True)
class HumanPathConfig:
    """The hand's periodic path: out, into the workspace, out again.

    p_H(t) = (p_r + p_e) / 2 - (p_e - p_r) / 2 cos(2 pi t / T + phi): at
    t = 0 (phi = 0) the hand is at the retracted point p_r, at T / 2 at the
    extended point p_e (where the TCP passes), with the peak speed
    pi |p_e - p_r| / T halfway. The forearm follows at a fixed offset behind
    the hand along the reach axis (p_e - p_r), which is also the capsules'
    axis.

    Attributes:
        hand_retracted_position_m: p_r (m), world, the hand's centre.
        hand_extended_position_m: p_e (m), world; |p_e - p_r| in
            [0.01, 2] m.
        period_s: T (s), in [0.5, 120].
        phase_rad: phi (rad), finite.
    """

    hand_retracted_position_m: tuple[float, float, float] = (0.95, 0.0, 0.25)
    hand_extended_position_m: tuple[float, float, float] = (0.55, 0.0, 0.25)
    period_s: float = 6.0
    phase_rad: float = 0.0

    def __post_init__(self) -> None:
        retracted = require_vector("hand_retracted_position_m", self.hand_retracted_position_m, 3)
        extended = require_vector("hand_extended_position_m", self.hand_extended_position_m, 3)
        object.__setattr__(self, "hand_retracted_position_m", retracted)
        object.__setattr__(self, "hand_extended_position_m", extended)
        stroke_m = float(np.linalg.norm(np.subtract(extended, retracted)))
        if not 0.01 <= stroke_m <= 2.0:
            raise ValueError(
                f"hand_extended_position_m = {extended!r} is out of range: its distance "
                f"from hand_retracted_position_m = {retracted!r} is {stroke_m!r} m, it "
                "must lie in [0.01, 2] m"
            )
        require_in_range("period_s", self.period_s, 0.5, 120.0)
        require_finite("phase_rad", self.phase_rad)

    @property
    def midpoint_m(self) -> np.ndarray:
        """(p_r + p_e) / 2 (m)."""
        return 0.5 * (np.array(self.hand_retracted_position_m) + self.hand_extended_position_m)

    @property
    def half_stroke_m(self) -> np.ndarray:
        """(p_e - p_r) / 2 (m), the per-axis amplitude."""
        return 0.5 * (np.array(self.hand_extended_position_m) - self.hand_retracted_position_m)

    @property
    def reach_direction(self) -> np.ndarray:
        """Unit vector from p_r to p_e (the forearm-to-fingers axis)."""
        stroke = self.half_stroke_m
        return stroke / np.linalg.norm(stroke)

    @property
    def angular_frequency_rad_per_s(self) -> float:
        """2 pi / T (rad/s)."""
        return 2.0 * math.pi / self.period_s

    def hand_position_m(self, time_s: float) -> np.ndarray:
        """p_H(t) (m), the hand's centre."""
        angle = self.angular_frequency_rad_per_s * time_s + self.phase_rad
        return self.midpoint_m - self.half_stroke_m * math.cos(angle)

    def hand_velocity_m_per_s(self, time_s: float) -> np.ndarray:
        """dp_H/dt (m/s)."""
        omega = self.angular_frequency_rad_per_s
        return self.half_stroke_m * omega * math.sin(omega * time_s + self.phase_rad)


@dataclasses.dataclass(frozen=True)
class HumanPartConfig:
    """One body region of the human, a capsule.

    Attributes:
        region: Name in ``msea_drake.core.iso15066.BODY_REGIONS``.
        radius_m: Capsule radius (m), in [0.005, 0.2].
        length_m: Capsule cylinder length (m, without the caps), in [0, 1].
    """

    region: str
    radius_m: float
    length_m: float

    def __post_init__(self) -> None:
        body_region(self.region)
        require_in_range("radius_m", self.radius_m, 0.005, 0.2)
        require_in_range("length_m", self.length_m, 0.0, 1.0)

    @property
    def body_region(self) -> BodyRegion:
        """The region's ISO/TS 15066 figures."""
        return body_region(self.region)


@dataclasses.dataclass(frozen=True)
class ArmSceneConfig:
    """Parameters of the arm scene.

    Attributes:
        plant: Drake's plant settings. ``time_step`` > 0 (a discrete plant),
            ``contact_model`` one of ``CONTACT_MODELS``,
            ``discrete_contact_approximation`` one of "lagged", "similar",
            "sap", and ``use_sampled_output_ports`` must be False (the
            contact results are those of the step about to be taken, and a
            Python controller runs once per step; see the slider scene).
        robot: The arm: its model file, TCP frame, base pose, home posture
            and limits (:class:`msea_drake.robots.model.RobotModelConfig`;
            default: our Panda).
        robot_initial_position_rad: q(0) (rad), one value per joint within
            the model's limits; None: ``robot.home_position_rad``.
        mesh_visuals: "capsules" (default), "meshes" (the real Panda meshes
            from the optional ``example-robot-data`` package; ValueError at
            build time if it is missing) or "auto" (meshes when installed).
            Only the default Panda has a capsule and a mesh variant; any
            other model is drawn with its own visuals.
        hand: The human hand (ISO region "hand"), when ``human_parts`` is
            empty.
        forearm: The human forearm (ISO region "forearm"), likewise.
        human_path: The hand's path; the forearm keeps a fixed offset.
        human_parts: The person as a list of parts
            (:class:`msea_drake.humans.parts.HumanPart`, docs/people.md);
            empty: the hand and the forearm above (:attr:`parts`).
        sensor_broadphase_distance_m: None: the range sensor queries every
            robot x human geometry pair itself. A distance D (m) in
            [0.05, 5]: its full search is one SceneGraph broadphase query
            of the pairs within D (``RangeSensor``'s
            ``broadphase_distance_m``).
        human_hold_stiffness_N_per_m: PD stiffness (N/m) of the soft hold,
            in [1, 1e5].
        human_hold_damping_ratio: Damping ratio of that PD per body (b =
            2 zeta sqrt(k m_H)), in [0, 10].
        friction_coefficient: Coulomb friction (static = dynamic) on every
            geometry, in [0, 2].
        hunt_crossley_dissipation_s_per_m: d (s/m) on every geometry, >= 0.
        relaxation_time_s: SAP's tau (s) on every geometry, >= 0.
        robot_point_stiffness_N_per_m: The robot's point-contact stiffness
            (N/m), > 1.01 x the stiffest human region (75 N/mm).
        robot_resolution_hint_m: Rigid-hydroelastic mesh resolution of the
            robot's capsules (m), in [0.002, 0.1], for a 2 cm radius; each
            capsule's edge scales with its radius
            (:func:`robot_resolution_hint_for_m`).
        human_resolution_hint_m: Compliant-hydroelastic mesh resolution of
            the human's capsules (m), in [0.002, 0.1].
        hydroelastic_reference_robot_radius_m: r_ref (m) in the modulus
            calibration (module docstring), in [0.005, 0.2].
        table_size_m: Table top box (m), each in (0, 5].
        table_center_xy_m: Table top centre (m), world x, y.
        table_hydroelastic_modulus_Pa: The table's (compliant) modulus (Pa).
        table_point_stiffness_N_per_m: The table's point stiffness (N/m).
        human_table_contact: False (default): the person does not collide
            with the table (a collision filter). True: it does, so a part
            can lie on it (``HumanPart.rests_on_table``); at build time no
            part may start more than ``TABLE_START_TOLERANCE_M`` inside the
            table, and a resting part must touch its top.
    """

    plant: MultibodyPlantConfig = dataclasses.field(default_factory=default_plant_config)
    robot: RobotModelConfig = RobotModelConfig()
    robot_initial_position_rad: tuple[float, ...] | None = None
    mesh_visuals: str = "capsules"
    hand: HumanPartConfig = HumanPartConfig("hand", 0.03, 0.10)
    forearm: HumanPartConfig = HumanPartConfig("forearm", 0.04, 0.22)
    human_path: HumanPathConfig = HumanPathConfig()
    human_parts: tuple[HumanPart, ...] = ()
    sensor_broadphase_distance_m: float | None = None
    human_hold_stiffness_N_per_m: float = 1e3
    human_hold_damping_ratio: float = 1.0
    friction_coefficient: float = 0.2
    hunt_crossley_dissipation_s_per_m: float = 0.2
    relaxation_time_s: float = 0.01
    robot_point_stiffness_N_per_m: float = 1e8
    robot_resolution_hint_m: float = 0.005
    human_resolution_hint_m: float = 0.01
    hydroelastic_reference_robot_radius_m: float = 0.04
    table_size_m: tuple[float, float, float] = (1.2, 1.2, 0.04)
    table_center_xy_m: tuple[float, float] = (0.3, 0.0)
    table_hydroelastic_modulus_Pa: float = 1e8
    table_point_stiffness_N_per_m: float = 1e6
    human_table_contact: bool = False

    def __post_init__(self) -> None:
        plant = self.plant
        if not isinstance(plant, MultibodyPlantConfig):
            raise ValueError(f"plant = {plant!r} is not allowed: it must be a MultibodyPlantConfig")
        require_positive("plant.time_step", plant.time_step)
        require_choice("plant.contact_model", plant.contact_model, CONTACT_MODELS)
        require_choice(
            "plant.discrete_contact_approximation",
            plant.discrete_contact_approximation,
            DISCRETE_CONTACT_APPROXIMATIONS,
        )
        if plant.use_sampled_output_ports:
            raise ValueError(
                "plant.use_sampled_output_ports = True is not allowed: it must be False "
                "(contact results of the current step; one controller tick per step)"
            )
        if not isinstance(self.robot, RobotModelConfig):
            raise ValueError(
                f"robot = {self.robot!r} is not allowed: it must be a RobotModelConfig"
            )
        info = make_arm_control_plant(self.robot).info
        if self.robot_initial_position_rad is None:
            object.__setattr__(self, "robot_initial_position_rad", tuple(info.home_position_rad))
        initial = tuple(float(value) for value in self.robot_initial_position_rad)
        if len(initial) != info.num_joints:
            raise ValueError(
                f"robot_initial_position_rad = {self.robot_initial_position_rad!r} is not "
                f"allowed: it must have {info.num_joints} values (one per joint of the model)"
            )
        for index, (value, (low, high)) in enumerate(
            zip(initial, info.position_limits_rad, strict=True)
        ):
            require_in_range(f"robot_initial_position_rad[{index}]", value, low, high)
        object.__setattr__(self, "robot_initial_position_rad", initial)
        require_choice("mesh_visuals", self.mesh_visuals, MESH_VISUAL_CHOICES)
        for name in ("hand", "forearm", "human_path"):
            expected = HumanPathConfig if name == "human_path" else HumanPartConfig
            if not isinstance(getattr(self, name), expected):
                raise ValueError(
                    f"{name} = {getattr(self, name)!r} is not allowed: it must be a "
                    f"{expected.__name__}"
                )
        require_in_range("human_hold_stiffness_N_per_m", self.human_hold_stiffness_N_per_m, 1, 1e5)
        require_in_range("human_hold_damping_ratio", self.human_hold_damping_ratio, 0.0, 10.0)
        require_in_range("friction_coefficient", self.friction_coefficient, 0.0, 2.0)
        require_non_negative(
            "hunt_crossley_dissipation_s_per_m", self.hunt_crossley_dissipation_s_per_m
        )
        require_non_negative("relaxation_time_s", self.relaxation_time_s)
        object.__setattr__(self, "human_parts", validate_parts(self.human_parts))
        if self.sensor_broadphase_distance_m is not None:
            require_in_range(
                "sensor_broadphase_distance_m", self.sensor_broadphase_distance_m, 0.05, 5.0
            )
        stiffest_N_per_m = max(part.body_region.stiffness_N_per_m for part in self.parts)
        require_in_range(
            "robot_point_stiffness_N_per_m",
            self.robot_point_stiffness_N_per_m,
            1.01 * stiffest_N_per_m,
            1e12,
        )
        require_in_range("robot_resolution_hint_m", self.robot_resolution_hint_m, 0.002, 0.1)
        require_in_range("human_resolution_hint_m", self.human_resolution_hint_m, 0.002, 0.1)
        require_in_range(
            "hydroelastic_reference_robot_radius_m",
            self.hydroelastic_reference_robot_radius_m,
            0.005,
            0.2,
        )
        size = require_vector("table_size_m", self.table_size_m, 3)
        for index, value in enumerate(size):
            require_in_range(f"table_size_m[{index}]", value, 0.0, 5.0, low_inclusive=False)
        object.__setattr__(self, "table_size_m", size)
        center = tuple(float(value) for value in self.table_center_xy_m)
        if len(center) != 2:
            raise ValueError(
                f"table_center_xy_m = {self.table_center_xy_m!r} is not allowed: "
                "it must be 2 numbers"
            )
        for index, value in enumerate(center):
            require_finite(f"table_center_xy_m[{index}]", value)
        object.__setattr__(self, "table_center_xy_m", center)
        require_positive("table_hydroelastic_modulus_Pa", self.table_hydroelastic_modulus_Pa)
        require_positive("table_point_stiffness_N_per_m", self.table_point_stiffness_N_per_m)
        validate_table_contact(self.human_parts, self.human_table_contact)

    @property
    def parts(self) -> tuple[HumanPart, ...]:
        """The person's parts: ``human_parts``, or the hand and the forearm.

        The default person is two ``path`` parts of gain 1: the hand on the
        path and the forearm at :attr:`forearm_offset_m` behind it, both
        along the reach axis (the scene before parts were data).
        """
        if self.human_parts:
            return self.human_parts
        return tuple(
            HumanPart(
                name,
                part.region,
                shape="capsule",
                radius_m=part.radius_m,
                length_m=part.length_m,
                motion="path",
                position_m=offset_m,
            )
            for name, part, offset_m in (
                ("hand", self.hand, (0.0, 0.0, 0.0)),
                ("forearm", self.forearm, tuple(self.forearm_offset_m)),
            )
        )

    @property
    def forearm_offset_m(self) -> np.ndarray:
        """Forearm centre minus hand centre (m): back along the reach axis.

        Capsule end to capsule end the two overlap by about a hand radius at
        the wrist (they do not collide with each other).
        """
        distance_m = 0.5 * (self.hand.length_m + self.forearm.length_m) + self.forearm.radius_m
        return -distance_m * self.human_path.reach_direction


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
        return config.robot_resolution_hint_m
    scaled = config.robot_resolution_hint_m * radius_m() / RESOLUTION_REFERENCE_RADIUS_M
    return min(max(scaled, config.robot_resolution_hint_m), 0.1)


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


def panda_mesh_directory() -> Path | None:
    """Folder of the real Panda visual meshes, or None if not installed.

    They come with the optional ``example-robot-data`` package
    (``pip install msea_drake[meshes]``); nothing but the visuals uses them.
    """
    try:
        distribution = importlib.metadata.distribution(_MESH_DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        return None
    folder = Path(str(distribution.locate_file(_MESH_FOLDER)))
    if not (folder / "link0.dae").is_file():
        return None
    return folder


def panda_urdf_text(
    mesh_directory: Path | None = None, urdf_directory: Path = DEFAULT_URDF_DIRECTORY
) -> str:
    """The Panda URDF, optionally with the real meshes as visuals.

    Args:
        mesh_directory: None: keep the capsule visuals. Otherwise a folder
            with ``link0.dae`` ... ``link7.dae`` and ``hand.dae`` (see
            :func:`panda_mesh_directory`); each link's visuals are replaced
            by its mesh (the meshes are drawn in the link frames; the fixed
            fingers are drawn closed). Collision geometry is
            unchanged.
        urdf_directory: Folder holding ``panda.urdf``.

    Returns:
        URDF text for ``Parser.AddModelsFromString(text, "urdf")``.
    """
    path = urdf_directory / PANDA_URDF_FILENAME
    if mesh_directory is None:
        return path.read_text()
    ElementTree.register_namespace("drake", _DRAKE_NAMESPACE)
    root = ElementTree.parse(path).getroot()
    for link in root.findall("link"):
        name = link.get("name")
        if name not in PANDA_MESH_LINKS:
            continue
        for visual in link.findall("visual"):
            link.remove(visual)
        mesh_name = "hand.dae" if name == "panda_hand" else f"{name.removeprefix('panda_')}.dae"
        visual = ElementTree.SubElement(link, "visual", name=f"{name}_mesh")
        geometry = ElementTree.SubElement(visual, "geometry")
        mesh_path = (Path(mesh_directory) / mesh_name).resolve()
        ElementTree.SubElement(geometry, "mesh", filename=mesh_path.as_uri())
        if name == "panda_hand":
            # The fixed fingers, closed, where Franka's finger joints sit.
            finger_uri = (Path(mesh_directory) / "finger.dae").resolve().as_uri()
            for side, yaw in (("left", "0"), ("right", repr(math.pi))):
                finger = ElementTree.SubElement(link, "visual", name=f"{name}_{side}_finger")
                ElementTree.SubElement(finger, "origin", xyz="0 0 0.0584", rpy=f"0 0 {yaw}")
                finger_geometry = ElementTree.SubElement(finger, "geometry")
                ElementTree.SubElement(finger_geometry, "mesh", filename=finger_uri)
    return ElementTree.tostring(root, encoding="unicode")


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


def _resolve_mesh_directory(choice: str) -> Path | None:
    if choice == "capsules":
        return None
    directory = panda_mesh_directory()
    if directory is None and choice == "meshes":
        raise ValueError(
            "mesh_visuals = 'meshes' is not allowed: the optional package "
            f"{_MESH_DISTRIBUTION!r} is not installed (pip install msea_drake[meshes])"
        )
    return directory


def _table_urdf_text(config: ArmSceneConfig) -> str:
    size = " ".join(repr(value) for value in config.table_size_m)
    x_m, y_m = config.table_center_xy_m
    z_m = config.robot.base_position_m[2] - 0.5 * config.table_size_m[2]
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


def _set_proximity(
    scene_graph: SceneGraph, plant: MultibodyPlant, geometry_id: GeometryId, properties
) -> None:
    scene_graph.AssignRole(plant.get_source_id(), geometry_id, properties, RoleAssign.kReplace)


def _contact_material(config: ArmSceneConfig, point_stiffness_N_per_m: float):
    properties = ProximityProperties()
    mu = config.friction_coefficient
    AddContactMaterial(
        dissipation=config.hunt_crossley_dissipation_s_per_m,
        point_stiffness=point_stiffness_N_per_m,
        friction=CoulombFriction(mu, mu),
        properties=properties,
    )
    properties.AddProperty("material", "relaxation_time", config.relaxation_time_s)
    return properties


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

    path = HumanPathGeometry.of(config.human_path)
    human = add_human_models(
        plant,
        parser,
        config.parts,
        path,
        config.human_hold_stiffness_N_per_m,
        config.human_hold_damping_ratio,
    )

    robot_geometry_ids = _set_contact_properties(config, plant, scene_graph, robot_model, human)
    plant.Finalize()
    table_geometry_ids = tuple(plant.GetCollisionGeometriesForBody(plant.GetBodyByName("table")))
    if config.human_table_contact:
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
        sensor_broadphase_distance_m=config.sensor_broadphase_distance_m,
        human_table_contact=config.human_table_contact,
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
                config.human_resolution_hint_m,
                config.hydroelastic_reference_robot_radius_m,
            )
            _set_proximity(scene_graph, plant, geometry_id, properties)
            human_ids.append(geometry_id)

    table_body = plant.GetBodyByName("table")
    table_ids = plant.GetCollisionGeometriesForBody(table_body)
    for geometry_id in table_ids:
        properties = _contact_material(config, config.table_point_stiffness_N_per_m)
        AddCompliantHydroelasticProperties(
            max(config.table_size_m), config.table_hydroelastic_modulus_Pa, properties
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
    if not config.human_table_contact:
        manager.Apply(
            CollisionFilterDeclaration().ExcludeBetween(
                GeometrySet(human_ids), GeometrySet(table_ids)
            )
        )
    return tuple(robot_ids)


@dataclasses.dataclass(frozen=True)
class ArmControlPlant:
    """The robot-only plant a controller evaluates its model on.

    Attributes:
        plant: A finalized continuous MultibodyPlant with only the arm
            (welded like in the scene, no geometry).
        robot_model: The arm's model instance.
        tcp_frame: The TCP frame (``robot.tcp_frame``, or the frame at
            ``robot.tcp_offset_m`` from it).
        torque_limits_N_m: tau_max (n,) (N m): ``robot.torque_limits_N_m``
            or the actuators' effort limits.
        info: What else the model says (joints, limits, home posture).
    """

    plant: MultibodyPlant
    robot_model: ModelInstanceIndex
    tcp_frame: Frame
    torque_limits_N_m: tuple[float, ...]
    info: RobotModel


@functools.lru_cache(maxsize=16)
def make_arm_control_plant(robot: RobotModelConfig = RobotModelConfig()) -> ArmControlPlant:
    """Builds the controller's robot-only plant (M(q), Jacobians, gravity).

    Built from the same ``robot`` section as the scene's arm (the same model
    file, base pose and limits), once per section: the result is cached and
    shared (a finalized plant is read-only; each user makes its own
    Context).

    Args:
        robot: The ``robot`` section (default: our Panda at the origin).

    Returns:
        The plant and its handles. Use its own Context; Drake's C++
        ``InverseDynamicsController`` accepts it as the robot model too.

    Raises:
        ValueError: naming the ``robot.*`` key the model contradicts.
    """
    plant = MultibodyPlant(time_step=0.0)
    # No SceneGraph: collision geometry is not read, so nothing to convert.
    robot_model = add_robot_model(plant, dataclasses.replace(robot, collision="as_is"))
    plant.Finalize()
    info = robot_model_info(plant, robot_model, robot)
    return ArmControlPlant(
        plant=plant,
        robot_model=robot_model,
        tcp_frame=info.tcp_frame,
        torque_limits_N_m=tuple(float(value) for value in info.torque_limits_N_m),
        info=info,
    )
