"""Typed scenario configuration, loadable from YAML.

A :class:`Scenario` describes one 1-DOF experiment: robot, reference, moving
obstacle, contact, range sensor and the parameters of the three controllers.
It is a tree of plain dataclasses so that ``pydrake.common.yaml`` can load it
(unknown keys are refused); :meth:`Scenario.validate` converts it into the
validated, frozen core parameter objects and raises ``ValueError`` naming the
offending parameter. ``msea_drake/scenarios/paper.yaml`` holds the Section V
values.
"""

import dataclasses
import math
from importlib import resources
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from msea_drake.core.braking import BrakingLimits
from msea_drake.core.bubble import ObstacleBubbleParams
from msea_drake.core.controllers import (
    ImpedanceController,
    MseaController,
    SeaController,
)
from msea_drake.core.estimator import EstimatorParams
from msea_drake.core.fsm import StageSwitchingParams
from msea_drake.core.metric import SafetyMetricParams
from msea_drake.core.params import ImpedanceGains, MseaParams, RobotLimits, SeaLimits
from msea_drake.core.validation import (
    require_choice,
    require_non_negative,
    require_positive,
)

CONTROLLER_NAMES = ("IC", "SEA", "MSEA")


@dataclasses.dataclass
class RobotConfig:
    """The robot (Section III.A): mass, actuator limits, control period."""

    mass_kg: float = 1.0
    max_force_N: float = 100.0
    max_jerk_m_per_s3: float = 1000.0
    control_period_s: float = 1e-3
    initial_position_m: float = 0.0


@dataclasses.dataclass
class SinusoidConfig:
    """x(t) = offset + amplitude sin(omega t + phase), in m."""

    offset_m: float = 0.0
    amplitude_m: float = 2.0
    angular_frequency_rad_per_s: float = 1.0
    phase_rad: float = 0.0

    def position_m(self, time_s):
        """x(t) (works on floats and numpy arrays)."""
        return self.offset_m + self.amplitude_m * np.sin(
            self.angular_frequency_rad_per_s * np.asarray(time_s) + self.phase_rad
        )

    def velocity_m_per_s(self, time_s):
        """xdot(t) (works on floats and numpy arrays)."""
        omega = self.angular_frequency_rad_per_s
        return self.amplitude_m * omega * np.cos(omega * np.asarray(time_s) + self.phase_rad)

    @property
    def max_speed_m_per_s(self) -> float:
        """max |xdot| over time."""
        return abs(self.amplitude_m * self.angular_frequency_rad_per_s)


@dataclasses.dataclass
class ObstacleConfig:
    """The moving obstacle: path, mass, and its safety-bubble model (eq. 10)."""

    path: SinusoidConfig = dataclasses.field(
        default_factory=lambda: SinusoidConfig(offset_m=2.5, amplitude_m=-1.0)
    )
    mass_kg: float = 5.0
    nominal_bubble_m: float = 0.05
    speed_reference_m_per_s: float = 1.0
    sample_period_reference_s: float = 0.1
    frontal_gain: float = 1.0
    meeting_angle_rad: float = math.pi


@dataclasses.dataclass
class ContactConfig:
    """Compliant point contact: k_m of eq. (3) and a little dissipation."""

    stiffness_N_per_m: float = 100.0
    dissipation_s_per_m: float = 0.001
    plant_time_step_s: float = 1e-3


@dataclasses.dataclass
class SensorConfig:
    """Range sensor and the eq. (11) estimator."""

    sample_period_s: float = 0.02
    noise_sigma_m: float = 0.005
    window_size: int = 5
    perception_range_m: float = 1.5
    dropout_probability: float = 0.0
    estimator_mode: str = "line_fit"


@dataclasses.dataclass
class IcConfig:
    """Constant impedance control, eq. (4)."""

    stiffness_N_per_m: float = 100.0
    damping_N_s_per_m: float = 20.0


@dataclasses.dataclass
class SeaConfig:
    """The SEA baseline of [14]: energy and power limits at all times."""

    stiffness_N_per_m: float = 100.0
    energy_limit_J: float = 3.0
    power_limit_W: float = 5.0


@dataclasses.dataclass
class MseaConfig:
    """The multi-stage controller (Section IV) and its FSM (Remark 8)."""

    free_motion_stiffness_N_per_m: float = 400.0
    contact_stiffness_N_per_m: float = 100.0
    max_energy_J: float = 10.0
    safe_energy_J: float = 1.0
    safe_power_W: float = 0.5
    damping_saturation_N_s_per_m: float = 200.0
    initial_tank_state: float = 5.0
    min_tank_energy_J: float = 0.1
    min_braking_time_s: float = 0.05
    stiffness_blend_time_s: float = 0.2
    braking_plan_mode: str = "exact"
    stiffness_ramp_target: str = "handover"
    distance_margin_m: float = 0.1
    force_margin_N: float = 0.5
    min_dwell_s: float = 0.05


@dataclasses.dataclass
class ValidatedScenario:
    """The core parameter objects a Scenario turns into."""

    robot: RobotLimits
    ic: ImpedanceGains
    sea: SeaLimits
    msea: MseaParams
    metric: SafetyMetricParams
    estimator: EstimatorParams

    def make_controller(self, name: str):
        """The core controller for "IC", "SEA" or "MSEA"."""
        require_choice("controller", name, CONTROLLER_NAMES)
        if name == "IC":
            return ImpedanceController(self.robot, self.ic)
        if name == "SEA":
            return SeaController(self.robot, self.sea)
        return MseaController(self.robot, self.msea)


@dataclasses.dataclass
class Scenario:
    """One 1-DOF experiment (the default is the paper's Section V)."""

    name: str = "paper"
    duration_s: float = 4.0 * math.pi
    seed: int = 0
    robot: RobotConfig = dataclasses.field(default_factory=RobotConfig)
    reference: SinusoidConfig = dataclasses.field(default_factory=SinusoidConfig)
    obstacle: ObstacleConfig = dataclasses.field(default_factory=ObstacleConfig)
    contact: ContactConfig = dataclasses.field(default_factory=ContactConfig)
    sensor: SensorConfig = dataclasses.field(default_factory=SensorConfig)
    ic: IcConfig = dataclasses.field(default_factory=IcConfig)
    sea: SeaConfig = dataclasses.field(default_factory=SeaConfig)
    msea: MseaConfig = dataclasses.field(default_factory=MseaConfig)

    def validate(self) -> ValidatedScenario:
        """Builds the core parameters; raises ValueError on a bad value."""
        require_positive("duration_s", self.duration_s)
        require_non_negative("seed", self.seed)
        robot = RobotLimits(
            mass_kg=self.robot.mass_kg,
            max_force_N=self.robot.max_force_N,
            max_jerk_m_per_s3=self.robot.max_jerk_m_per_s3,
            control_period_s=self.robot.control_period_s,
        )
        require_positive("contact.stiffness_N_per_m", self.contact.stiffness_N_per_m)
        require_non_negative("contact.dissipation_s_per_m", self.contact.dissipation_s_per_m)
        if not math.isclose(self.contact.plant_time_step_s, robot.control_period_s, rel_tol=1e-9):
            raise ValueError(
                f"contact.plant_time_step_s = {self.contact.plant_time_step_s!r} is not allowed: "
                f"it must equal robot.control_period_s = {robot.control_period_s!r} (the "
                "controller's zero-order hold is evaluated once per plant step)"
            )
        require_non_negative("sensor.noise_sigma_m", self.sensor.noise_sigma_m)
        if not 0.0 <= self.sensor.dropout_probability < 1.0:
            raise ValueError(
                f"sensor.dropout_probability = {self.sensor.dropout_probability!r} is out of "
                "range: it must lie in [0, 1)"
            )
        estimator = EstimatorParams(
            sample_period_s=self.sensor.sample_period_s,
            window_size=self.sensor.window_size,
            noise_sigma_floor_m=self.sensor.noise_sigma_m,
            perception_range_m=self.sensor.perception_range_m,
            mode=self.sensor.estimator_mode,
        )
        bubble = ObstacleBubbleParams(
            nominal_bubble_m=self.obstacle.nominal_bubble_m,
            speed_reference_m_per_s=self.obstacle.speed_reference_m_per_s,
            sample_period_reference_s=self.obstacle.sample_period_reference_s,
            frontal_impact_gain=self.obstacle.frontal_gain,
            default_meeting_angle_rad=self.obstacle.meeting_angle_rad,
        )
        metric = SafetyMetricParams(
            braking=BrakingLimits(
                max_acceleration_m_per_s2=robot.max_acceleration_m_per_s2,
                max_jerk_m_per_s3=robot.max_jerk_m_per_s3,
                control_period_s=robot.control_period_s,
            ),
            bubble=bubble,
            estimator=estimator,
        )
        m = self.msea
        msea = MseaParams(
            free_motion_stiffness_N_per_m=m.free_motion_stiffness_N_per_m,
            contact_stiffness_N_per_m=m.contact_stiffness_N_per_m,
            max_energy_J=m.max_energy_J,
            safe_energy_J=m.safe_energy_J,
            safe_power_W=m.safe_power_W,
            damping_saturation_N_s_per_m=m.damping_saturation_N_s_per_m,
            initial_tank_state=m.initial_tank_state,
            min_tank_energy_J=m.min_tank_energy_J,
            min_braking_time_s=m.min_braking_time_s,
            stiffness_blend_time_s=m.stiffness_blend_time_s,
            braking_plan_mode=m.braking_plan_mode,
            stiffness_ramp_target=m.stiffness_ramp_target,
            switching=StageSwitchingParams(
                distance_margin_m=m.distance_margin_m,
                force_margin_N=m.force_margin_N,
                min_dwell_s=m.min_dwell_s,
            ),
        )
        # Remark 5: the reference must be trackable within E_max.
        msea.check_reference_speed(robot.mass_kg, self.reference.max_speed_m_per_s)
        return ValidatedScenario(
            robot=robot,
            ic=ImpedanceGains(self.ic.stiffness_N_per_m, self.ic.damping_N_s_per_m),
            sea=SeaLimits(
                self.sea.stiffness_N_per_m,
                self.sea.energy_limit_J,
                self.sea.power_limit_W,
            ),
            msea=msea,
            metric=metric,
            estimator=estimator,
        )


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Loads a scenario YAML file (None: the packaged paper scenario).

    Raises:
        ValueError: on unknown keys or invalid values (validated at load).
    """
    if path is None:
        text = resources.files("msea_drake.scenarios").joinpath("paper.yaml").read_text()
    else:
        text = Path(path).read_text()
    try:
        scenario = yaml_load_typed(schema=Scenario, data=text)
    except RuntimeError as error:
        raise ValueError(f"scenario {path or 'paper.yaml'}: {error}") from error
    scenario.validate()
    return scenario
