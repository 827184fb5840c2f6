"""The arm scene's configuration: :class:`ArmSceneConfig` and the person's path and parts.

:class:`ArmSceneConfig` (plant, robot, table, person, contact and mesh
settings, validated), :class:`HumanPathConfig`, :class:`HumanPartConfig` and
:func:`default_plant_config`; what ``msea_drake.scenes.arm.world.add_arm_scene``
builds from. Moved from ``msea_drake.scenes.arm.world``, which re-exports
them.
"""

import dataclasses
import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlantConfig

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
from msea_drake.humans.parts import HumanPart, validate_parts, validate_table_contact
from msea_drake.robots.model import RobotModelConfig
from msea_drake.scenes.arm.control_plant import make_arm_control_plant
from msea_drake.scenes.arm.panda import MESH_VISUAL_CHOICES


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
