"""The arm scene's configuration: :class:`ArmSceneSection` (the YAML) and :class:`ArmSceneConfig`.

:class:`ArmSceneSection` is the arm scenario's ``scene:`` section, every
YAML-settable scene value, validated: the person
(:class:`msea_drake.humans.person.PersonConfig`, which it derives from) and
the contact model, contact, mesh, table and sensor keys.
:class:`ArmSceneConfig` is what ``msea_drake.scenes.arm.world.add_arm_scene``
builds from: such a section (``scene``), the plant settings (its time step;
:func:`plant_config` makes them from the section), the robot model, q(0),
the visuals and the scene's fixed contact constants.
:class:`HumanPathConfig` is re-exported from ``msea_drake.humans.person``.
Moved from ``msea_drake.scenes.arm.world``, which re-exports these names.
"""

import dataclasses

from pydrake.multibody.plant import MultibodyPlantConfig

from msea_drake.core.contact import CONTACT_MODELS, DISCRETE_CONTACT_APPROXIMATIONS
from msea_drake.core.validation import (
    require_choice,
    require_in_range,
    require_non_negative,
    require_positive,
    require_vector,
)
from msea_drake.humans.person import HumanPathConfig, PersonConfig
from msea_drake.robots.model import RobotModelConfig
from msea_drake.scenes.arm.control_plant import make_arm_control_plant
from msea_drake.scenes.arm.panda import MESH_VISUAL_CHOICES

__all__ = [
    "ArmSceneConfig",
    "ArmSceneSection",
    "HumanPathConfig",
    "default_plant_config",
    "plant_config",
]


@dataclasses.dataclass(frozen=True)
class ArmSceneSection(PersonConfig):
    """The arm scenario's YAML ``scene:`` section: every YAML-settable scene value.

    A :class:`msea_drake.humans.person.PersonConfig` (the person's keys
    ``human_path``, ``human_hold_stiffness_N_per_m``, ``human_parts``,
    ``human_table_contact``) plus the plant's contact model and the contact,
    mesh, table and sensor keys below. :class:`ArmSceneConfig` embeds it
    (``ArmSceneConfig.scene``), and the world reads these values there.

    Attributes:
        contact_model: Drake's contact model (``CONTACT_MODELS``); with
            ``discrete_contact_approximation`` it makes the plant's
            ``MultibodyPlantConfig`` (:func:`plant_config`).
        discrete_contact_approximation: "lagged", "similar" or "sap".
        hunt_crossley_dissipation_s_per_m: d (s/m) on every geometry, >= 0.
        friction_coefficient: Coulomb friction (static = dynamic) on every
            geometry, in [0, 2].
        robot_resolution_hint_m: rigid-hydroelastic mesh resolution (m) of
            the robot's capsules, in [0.002, 0.1], for a 2 cm radius; each
            capsule's edge scales with its radius
            (:func:`msea_drake.scenes.arm.contact_properties.robot_resolution_hint_for_m`).
        human_resolution_hint_m: compliant-hydroelastic mesh resolution (m)
            of the human's capsules, in [0.002, 0.1].
        table_size_m: the table top box (m), each in (0, 5]; its top is at
            the robot base's height.
        table_center_xy_m: the table top's centre (m), world x, y, finite.
        sensor_broadphase_distance_m: null: the range sensor queries every
            robot x human geometry pair itself. A distance D (m) in
            [0.05, 5]: its full search is one SceneGraph broadphase query of
            the pairs within D (``RangeSensor``'s ``broadphase_distance_m``).
    """

    contact_model: str = "hydroelastic_with_fallback"
    discrete_contact_approximation: str = "lagged"
    hunt_crossley_dissipation_s_per_m: float = 0.2
    friction_coefficient: float = 0.2
    robot_resolution_hint_m: float = 0.005
    human_resolution_hint_m: float = 0.01
    table_size_m: tuple[float, float, float] = (1.2, 1.2, 0.04)
    table_center_xy_m: tuple[float, float] = (0.3, 0.0)
    sensor_broadphase_distance_m: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.sensor_broadphase_distance_m is not None:
            require_in_range(
                "sensor_broadphase_distance_m", self.sensor_broadphase_distance_m, 0.05, 5.0
            )
        size = require_vector("table_size_m", self.table_size_m, 3)
        for index, value in enumerate(size):
            require_in_range(f"table_size_m[{index}]", value, 0.0, 5.0, low_inclusive=False)
        object.__setattr__(self, "table_size_m", size)
        center = require_vector("table_center_xy_m", self.table_center_xy_m, 2)
        object.__setattr__(self, "table_center_xy_m", center)
        require_in_range("robot_resolution_hint_m", self.robot_resolution_hint_m, 0.002, 0.1)
        require_in_range("human_resolution_hint_m", self.human_resolution_hint_m, 0.002, 0.1)
        require_choice("contact_model", self.contact_model, CONTACT_MODELS)
        require_choice(
            "discrete_contact_approximation",
            self.discrete_contact_approximation,
            DISCRETE_CONTACT_APPROXIMATIONS,
        )
        require_non_negative(
            "hunt_crossley_dissipation_s_per_m", self.hunt_crossley_dissipation_s_per_m
        )
        require_in_range("friction_coefficient", self.friction_coefficient, 0.0, 2.0)


def plant_config(scene: ArmSceneSection, time_step_s: float) -> MultibodyPlantConfig:
    """The arm scene's plant settings: the section's contact model, a discrete plant.

    Args:
        scene: the section (its ``contact_model`` and
            ``discrete_contact_approximation``).
        time_step_s: the plant's step (s), the controller's period.
    """
    return MultibodyPlantConfig(
        time_step=time_step_s,
        contact_model=scene.contact_model,
        discrete_contact_approximation=scene.discrete_contact_approximation,
        use_sampled_output_ports=False,
    )


def default_plant_config() -> MultibodyPlantConfig:
    """The default arm scene's plant settings (see :class:`ArmSceneConfig`): a 1 ms step."""
    return plant_config(ArmSceneSection(), 1e-3)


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
            ``msea_drake.scenes.arm.scene_config.scene_config`` makes it
            from ``scene`` (:func:`plant_config`).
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
        scene: The YAML-settable values (:class:`ArmSceneSection`): the
            person (path, parts, hold stiffness, table contact; a
            :class:`~msea_drake.humans.person.PersonConfig`), friction,
            dissipation, mesh resolutions, the table's box and the range
            sensor's broadphase distance. The world reads ``plant``, not
            ``scene.contact_model``.
        human_hold_damping_ratio: Damping ratio of the person's soft hold
            per body (b = 2 zeta sqrt(k m_H), k =
            ``scene.human_hold_stiffness_N_per_m``), in [0, 10].
        relaxation_time_s: SAP's tau (s) on every geometry, >= 0.
        robot_point_stiffness_N_per_m: The robot's point-contact stiffness
            (N/m), > 1.01 x the stiffest human region (75 N/mm).
        hydroelastic_reference_robot_radius_m: r_ref (m) in the modulus
            calibration (``msea_drake.scenes.arm.world``'s docstring), in
            [0.005, 0.2].
        table_hydroelastic_modulus_Pa: The table's (compliant) modulus (Pa),
            > 0.
        table_point_stiffness_N_per_m: The table's point stiffness (N/m),
            > 0.
    """

    plant: MultibodyPlantConfig = dataclasses.field(default_factory=default_plant_config)
    robot: RobotModelConfig = RobotModelConfig()
    robot_initial_position_rad: tuple[float, ...] | None = None
    mesh_visuals: str = "capsules"
    scene: ArmSceneSection = ArmSceneSection()
    human_hold_damping_ratio: float = 1.0
    relaxation_time_s: float = 0.01
    robot_point_stiffness_N_per_m: float = 1e8
    hydroelastic_reference_robot_radius_m: float = 0.04
    table_hydroelastic_modulus_Pa: float = 1e8
    table_point_stiffness_N_per_m: float = 1e6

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
        if not isinstance(self.scene, ArmSceneSection):
            raise ValueError(
                f"scene = {self.scene!r} is not allowed: it must be an ArmSceneSection"
            )
        require_in_range("human_hold_damping_ratio", self.human_hold_damping_ratio, 0.0, 10.0)
        require_non_negative("relaxation_time_s", self.relaxation_time_s)
        stiffest_N_per_m = max(part.body_region.stiffness_N_per_m for part in self.scene.parts)
        require_in_range(
            "robot_point_stiffness_N_per_m",
            self.robot_point_stiffness_N_per_m,
            1.01 * stiffest_N_per_m,
            1e12,
        )
        require_in_range(
            "hydroelastic_reference_robot_radius_m",
            self.hydroelastic_reference_robot_radius_m,
            0.005,
            0.2,
        )
        require_positive("table_hydroelastic_modulus_Pa", self.table_hydroelastic_modulus_Pa)
        require_positive("table_point_stiffness_N_per_m", self.table_point_stiffness_N_per_m)
