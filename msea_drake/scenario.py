"""Typed scenario configuration, loadable from YAML.

A :class:`Scenario` describes one 1-DOF experiment: robot, reference, moving
obstacle, contact, range sensor and the parameters of the three controllers.
Its sections *are* the validated, frozen core parameter objects
(:class:`~msea_drake.core.params.RobotLimits`,
:class:`~msea_drake.core.params.MseaParams`, ...), so every value is checked
once, at construction, and a bad one raises ``ValueError`` naming it.
:func:`load_scenario` reads YAML whose keys are the dataclass fields (unknown
keys are refused); ``msea_drake/scenarios/paper.yaml`` holds the Section V
values.
"""

import dataclasses
import functools
import math
import typing
from importlib import resources
from pathlib import Path

from pydrake.common.yaml import yaml_load_data

from msea_drake.core.braking import BrakingLimits
from msea_drake.core.bubble import ObstacleBubbleParams
from msea_drake.core.controllers import ImpedanceController, MseaController, SeaController
from msea_drake.core.estimator import EstimatorParams
from msea_drake.core.iso15066 import BODY_REGIONS
from msea_drake.core.metric import SafetyMetricParams
from msea_drake.core.params import ImpedanceGains, MseaParams, RobotLimits, SeaLimits
from msea_drake.core.sinusoid import Sinusoid
from msea_drake.core.validation import (
    require_choice,
    require_finite,
    require_in_range,
    require_int_at_least,
    require_non_negative,
    require_positive,
)

#: The controllers a scenario can name, and how each is built from it.
CONTROLLER_FACTORIES = {
    "IC": lambda scenario: ImpedanceController(scenario.robot, scenario.ic),
    "SEA": lambda scenario: SeaController(scenario.robot, scenario.sea),
    "MSEA": lambda scenario: MseaController(scenario.robot, scenario.msea),
}
CONTROLLER_NAMES = tuple(CONTROLLER_FACTORIES)
CONTACT_MODELS = ("point", "hydroelastic", "hydroelastic_with_fallback")
DISCRETE_CONTACT_APPROXIMATIONS = ("lagged", "similar", "sap")


@dataclasses.dataclass(frozen=True)
class ObstacleConfig:
    """The moving obstacle: its path, its body mass and its bubble model (eq. 10).

    Attributes:
        path: x_O(t), the obstacle's contact surface (Section V: 2.5 - sin t).
        mass_kg: the body's mass; it is driven by a stiff PD, so it barely
            matters for the motion and does not enter eq. (10) unless
            ``bubble.obstacle_mass_kg`` is set.
        bubble: the K functions and dbar_O of eq. (10).
        body_region: an ISO/TS 15066 body region the obstacle stands for
            (a key of ``msea_drake.core.iso15066.BODY_REGIONS``), or None. A
            label: ``msea_drake.campaign.regions`` turns it into values.
    """

    path: Sinusoid = Sinusoid(offset_m=2.5, amplitude_m=-1.0)
    mass_kg: float = 5.0
    bubble: ObstacleBubbleParams = ObstacleBubbleParams()
    body_region: str | None = None

    def __post_init__(self):
        require_positive("obstacle.mass_kg", self.mass_kg)
        if self.body_region is not None:
            require_choice("obstacle.body_region", self.body_region, tuple(BODY_REGIONS))


@dataclasses.dataclass(frozen=True)
class ContactConfig:
    """Compliant contact: k_m of eq. (3), the contact model, a little dissipation.

    Attributes:
        stiffness_N_per_m: k_m > 0, the series combination of eq. (3).
        dissipation_s_per_m: Hunt-Crossley d >= 0, just enough for the solver.
        plant_time_step_s: the discrete plant's step; must equal T_R (the
            controller's zero-order hold is evaluated once per plant step).
        contact_model: Drake's ``MultibodyPlantConfig.contact_model``:
            "point" (default, the paper's eq. 2), "hydroelastic" or
            "hydroelastic_with_fallback" (a compliant hydroelastic obstacle).
        discrete_contact_approximation: Drake's
            ``MultibodyPlantConfig.discrete_contact_approximation``: "lagged"
            (default), "similar" or "sap".
        hydroelastic_modulus_Pa: the obstacle's hydroelastic modulus E > 0;
            None: the E that gives a flat contact the stiffness k_m.
    """

    stiffness_N_per_m: float = 100.0
    dissipation_s_per_m: float = 0.001
    plant_time_step_s: float = 1e-3
    contact_model: str = "point"
    discrete_contact_approximation: str = "lagged"
    hydroelastic_modulus_Pa: float | None = None

    def __post_init__(self):
        require_positive("contact.stiffness_N_per_m", self.stiffness_N_per_m)
        require_non_negative("contact.dissipation_s_per_m", self.dissipation_s_per_m)
        require_positive("contact.plant_time_step_s", self.plant_time_step_s)
        require_choice("contact.contact_model", self.contact_model, CONTACT_MODELS)
        require_choice(
            "contact.discrete_contact_approximation",
            self.discrete_contact_approximation,
            DISCRETE_CONTACT_APPROXIMATIONS,
        )
        if self.hydroelastic_modulus_Pa is not None:
            require_positive("contact.hydroelastic_modulus_Pa", self.hydroelastic_modulus_Pa)


@dataclasses.dataclass(frozen=True)
class SensorConfig:
    """The simulated range sensor (its period is ``estimator.sample_period_s``).

    Attributes:
        noise_sigma_m: Gaussian range noise, >= 0.
        dropout_probability: probability in [0, 1) that a sample is lost.
    """

    noise_sigma_m: float = 0.005
    dropout_probability: float = 0.0

    def __post_init__(self):
        require_non_negative("sensor.noise_sigma_m", self.noise_sigma_m)
        require_in_range(
            "sensor.dropout_probability",
            self.dropout_probability,
            0.0,
            1.0,
            high_inclusive=False,
        )


@dataclasses.dataclass(frozen=True)
class Scenario:
    """One 1-DOF experiment (the defaults are the paper's Section V).

    Attributes:
        name: a label.
        duration_s: simulated time (s), > 0 (Section V: 4 pi).
        seed: sensor-noise seed, >= 0.
        robot: m_R, F_m, j_m and T_R.
        robot_initial_position_m: x_R(0) (m).
        reference: x_V(t) (Section V: 2 sin t).
        obstacle: x_O(t), its mass and bubble model.
        extra_obstacles: further obstacles (the slider's approach from the
            right too); the FSM acts on the most critical one.
        contact: k_m, dissipation and the plant step.
        sensor: range noise and dropout.
        estimator: eq. (11): T_s, window, sigma floor, d_P, mode.
        ic: k_0, b_0 of the IC baseline.
        sea: limits of the SEA baseline.
        msea: the multi-stage controller and its FSM thresholds.
    """

    name: str = "paper"
    duration_s: float = 4.0 * math.pi
    seed: int = 0
    robot: RobotLimits = RobotLimits()
    robot_initial_position_m: float = 0.0
    reference: Sinusoid = Sinusoid()
    obstacle: ObstacleConfig = ObstacleConfig()
    extra_obstacles: tuple[ObstacleConfig, ...] = ()
    contact: ContactConfig = ContactConfig()
    sensor: SensorConfig = SensorConfig()
    estimator: EstimatorParams = EstimatorParams()
    ic: ImpedanceGains = ImpedanceGains()
    sea: SeaLimits = SeaLimits()
    msea: MseaParams = MseaParams()

    def __post_init__(self):
        require_positive("duration_s", self.duration_s)
        require_int_at_least("seed", self.seed, 0)
        require_finite("robot_initial_position_m", self.robot_initial_position_m)
        for field in dataclasses.fields(self):
            expected = _field_types(type(self))[field.name]
            value = getattr(self, field.name)
            if dataclasses.is_dataclass(expected) and not isinstance(value, expected):
                raise ValueError(
                    f"{field.name} = {value!r} is not allowed: it must be a {expected.__name__}"
                )
        if not isinstance(self.extra_obstacles, tuple) or not all(
            isinstance(extra, ObstacleConfig) for extra in self.extra_obstacles
        ):
            raise ValueError(
                f"extra_obstacles = {self.extra_obstacles!r} is not allowed: it must be a "
                "list of obstacle sections"
            )
        if not math.isclose(
            self.contact.plant_time_step_s, self.robot.control_period_s, rel_tol=1e-9
        ):
            raise ValueError(
                f"contact.plant_time_step_s = {self.contact.plant_time_step_s!r} is not "
                f"allowed: it must equal robot.control_period_s = "
                f"{self.robot.control_period_s!r} (the controller's zero-order hold is "
                "evaluated once per plant step)"
            )
        # Remark 5: the reference must be trackable within E_max.
        self.msea.check_reference_speed(self.robot.mass_kg, self.reference.max_speed_m_per_s)

    @functools.cached_property
    def metric(self) -> SafetyMetricParams:
        """What eq. (7) needs: braking limits, bubble model, estimator (built once)."""
        return SafetyMetricParams(
            braking=BrakingLimits(
                max_acceleration_m_per_s2=self.robot.max_acceleration_m_per_s2,
                max_jerk_m_per_s3=self.robot.max_jerk_m_per_s3,
                control_period_s=self.robot.control_period_s,
            ),
            bubble=self.obstacle.bubble,
            estimator=self.estimator,
        )

    @property
    def obstacles(self) -> tuple[ObstacleConfig, ...]:
        """Every obstacle, the first one (``obstacle``) first."""
        return (self.obstacle, *self.extra_obstacles)

    def obstacle_metrics(self, count: int | None = None) -> tuple[SafetyMetricParams, ...]:
        """Eq. (7)'s parameters per obstacle: each with its own bubble model.

        Args:
            count: the scene's number of obstacles (None: this scenario's).
                A scene with more obstacles than the scenario describes uses
                the first obstacle's bubble model for the rest.
        """
        obstacles = self.obstacles
        count = len(obstacles) if count is None else count
        return tuple(
            dataclasses.replace(self.metric, bubble=obstacles[min(i, len(obstacles) - 1)].bubble)
            for i in range(count)
        )

    def make_controller(self, name: str):
        """The core controller named ``name`` (``CONTROLLER_NAMES``)."""
        require_choice("controller", name, CONTROLLER_NAMES)
        return CONTROLLER_FACTORIES[name](self)

    def with_values(self, values: dict) -> "Scenario":
        """A copy with some fields changed, by dotted path.

        Args:
            values: e.g. ``{"seed": 3, "msea.max_energy_J": 20.0}``.

        Raises:
            ValueError: for an unknown path or an invalid result.
        """
        scenario = self
        for path, value in values.items():
            scenario = _replace_path(scenario, path.split("."), value, path)
        return scenario


def _field_types(cls) -> dict:
    return typing.get_type_hints(cls)


def _tuple_item_type(annotation):
    """The dataclass T of ``tuple[T, ...]``, else None."""
    if typing.get_origin(annotation) is tuple:
        args = typing.get_args(annotation)
        if len(args) == 2 and args[1] is Ellipsis and dataclasses.is_dataclass(args[0]):
            return args[0]
    return None


def _replace_path(obj, names, value, full_path):
    name = names[0]
    if not dataclasses.is_dataclass(obj) or name not in {f.name for f in dataclasses.fields(obj)}:
        raise ValueError(f"{full_path!r} is not a scenario field")
    if len(names) > 1:
        value = _replace_path(getattr(obj, name), names[1:], value, full_path)
    return dataclasses.replace(obj, **{name: value})


def _from_data(cls, data, path: str):
    """Builds a (nested) frozen dataclass from YAML data, refusing unknown keys."""
    if not isinstance(data, dict):
        raise ValueError(f"{path or 'scenario'} = {data!r} is not allowed: it must be a mapping")
    types = _field_types(cls)
    names = [field.name for field in dataclasses.fields(cls) if field.init]
    unknown = sorted(set(data) - set(names))
    if unknown:
        where = path or "scenario"
        raise ValueError(f"{where}: unknown keys {unknown}; the allowed keys are {names}")
    kwargs = {}
    for key, value in data.items():
        expected = types[key]
        child = f"{path}.{key}" if path else key
        item_type = _tuple_item_type(expected)
        if dataclasses.is_dataclass(expected):
            value = _from_data(expected, value, child)
        elif item_type is not None:
            if not isinstance(value, list):
                raise ValueError(f"{child} = {value!r} is not allowed: it must be a list")
            value = tuple(
                _from_data(item_type, item, f"{child}[{index}]") for index, item in enumerate(value)
            )
        elif expected is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        kwargs[key] = value
    try:
        return cls(**kwargs)
    except ValueError as error:
        if not path:
            raise
        raise ValueError(f"{path}: {error}") from error


def scenario_from_yaml(text: str) -> Scenario:
    """A Scenario from YAML text (keys as in the dataclasses).

    Raises:
        ValueError: on unknown keys or invalid values.
    """
    data = yaml_load_data(text) or {}
    return _from_data(Scenario, data, "")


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
        return scenario_from_yaml(text)
    except ValueError as error:
        raise ValueError(f"scenario {path or 'paper.yaml'}: {error}") from error


def scenario_to_dict(scenario: Scenario) -> dict:
    """A JSON-ready dict of every field (for summary.json)."""
    return dataclasses.asdict(scenario)
