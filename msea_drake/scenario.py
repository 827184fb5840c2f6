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
import json
import math
import re
import types
import typing
from importlib import resources
from pathlib import Path

from pydrake.common.yaml import yaml_load_data

from msea_drake.core.braking import BrakingLimits
from msea_drake.core.bubble import ObstacleBubbleParams
from msea_drake.core.contact import CONTACT_MODELS, DISCRETE_CONTACT_APPROXIMATIONS
from msea_drake.core.controllers import (
    CONTROLLER_NAMES,
    ImpedanceController,
    MseaController,
    SeaController,
)
from msea_drake.core.estimator import EstimatorParams
from msea_drake.core.iso15066 import BODY_REGIONS, BodyRegion, body_region
from msea_drake.core.metric import SafetyMetricParams
from msea_drake.core.params import ImpedanceGains, MseaParams, RobotLimits, SeaLimits
from msea_drake.core.sinusoid import Sinusoid
from msea_drake.core.ssm import SsmController, SsmParams
from msea_drake.core.validation import (
    require_choice,
    require_finite,
    require_in_range,
    require_int_at_least,
    require_non_negative,
    require_positive,
)

#: How each controller a scenario can name (``CONTROLLER_NAMES``, the
#: canonical list of ``msea_drake.core.controllers``, re-exported here; the
#: paper job's default columns) is built from it.
CONTROLLER_FACTORIES = {
    "IC": lambda scenario: ImpedanceController(scenario.robot, scenario.ic),
    "SEA": lambda scenario: SeaController(scenario.robot, scenario.sea),
    "SSM": lambda scenario: SsmController(scenario.robot, scenario.ssm),
    "MSEA": lambda scenario: MseaController(scenario.robot, scenario.msea),
}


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
            (a key of ``msea_drake.core.iso15066.BODY_REGIONS``), or None. It
            sets the bubble's obstacle mass and stiffness (m_O = m_H and
            k_O = k, the K_m and K_s gains of eq. 10), overriding
            ``bubble.obstacle_mass_kg`` and ``bubble.obstacle_stiffness_n_per_m``,
            and gives the transient force limit contacts are judged against;
            the scenario's ``body_region`` section says whether it also sets
            k_m and E_SAFE.
    """

    path: Sinusoid = Sinusoid(offset_m=2.5, amplitude_m=-1.0)
    mass_kg: float = 5.0
    bubble: ObstacleBubbleParams = ObstacleBubbleParams()
    body_region: str | None = None

    def __post_init__(self):
        require_positive("obstacle.mass_kg", self.mass_kg)
        if self.body_region is not None:
            require_choice("obstacle.body_region", self.body_region, tuple(BODY_REGIONS))
            region = BODY_REGIONS[self.body_region]
            bubble = self.bubble
            if (bubble.obstacle_mass_kg, bubble.obstacle_stiffness_n_per_m) != (
                region.effective_mass_kg,
                region.stiffness_N_per_m,
            ):
                object.__setattr__(
                    self,
                    "bubble",
                    dataclasses.replace(
                        bubble,
                        obstacle_mass_kg=region.effective_mass_kg,
                        obstacle_stiffness_n_per_m=region.stiffness_N_per_m,
                    ),
                )

    @property
    def region(self) -> BodyRegion | None:
        """The ISO/TS 15066 figures of ``body_region`` (None without one)."""
        return None if self.body_region is None else body_region(self.body_region)


@dataclasses.dataclass(frozen=True)
class BodyRegionOptions:
    """What the obstacle's ISO/TS 15066 body region sets besides its bubble.

    With ``obstacle.body_region`` set (and only then):

    Attributes:
        contact_stiffness: also set the contact stiffness k_m of eq. (3)
            (``contact.stiffness_N_per_m``) to the region's k, overriding it.
        safe_energy: also set E_SAFE (``msea.safe_energy_J``) to
            F_T^2 / (2 k), the energy the region's spring stores at its
            transient force limit (ISO/TS 15066 Annex A), overriding it.
    """

    contact_stiffness: bool = False
    safe_energy: bool = False

    def __post_init__(self):
        for name in ("contact_stiffness", "safe_energy"):
            value = getattr(self, name)
            if not isinstance(value, bool):
                raise ValueError(
                    f"body_region.{name} = {value!r} is not allowed: it must be true or false"
                )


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


#: ``SensorConfig.closest_pair_search`` choices.
CLOSEST_PAIR_SEARCHES = ("sensor_period", "every_tick")


@dataclasses.dataclass(frozen=True)
class SensorConfig:
    """The simulated range sensor (its period is ``estimator.sample_period_s``).

    Attributes:
        noise_sigma_m: Gaussian range noise, >= 0.
        dropout_probability: probability in [0, 1) that a sample is lost.
        closest_pair_search: how the contact axis (normal, witness points)
            is found when an obstacle has several robot geometry pairs (an
            arm): "sensor_period" (default) searches every pair at each
            sample (every T_s) and follows the closest one in between, one
            query per obstacle and tick; "every_tick" searches every pair at
            every tick. The ranges are always the full search's. On the
            1-DOF slider (one pair) both are the same.
    """

    noise_sigma_m: float = 0.005
    dropout_probability: float = 0.0
    closest_pair_search: str = "sensor_period"

    def __post_init__(self):
        require_choice(
            "sensor.closest_pair_search", self.closest_pair_search, CLOSEST_PAIR_SEARCHES
        )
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
        ssm: the speed and separation monitoring baseline (S_p's T_r, a, C,
            Z_d, Z_r, and the nominal k_0, b_0 under the governor).
        body_region: whether ``obstacle.body_region`` also sets k_m and
            E_SAFE (see :class:`BodyRegionOptions`).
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
    # The Section V obstacle retreats after each contact (docs/interpretation.md).
    msea: MseaParams = MseaParams(stiffness_ramp_target="handover_closing")
    ssm: SsmParams = SsmParams()
    body_region: BodyRegionOptions = BodyRegionOptions()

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
        self._apply_body_region()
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
        if not math.isclose(self.ssm.control_period_s, self.robot.control_period_s, rel_tol=1e-9):
            raise ValueError(
                f"ssm.control_period_s = {self.ssm.control_period_s!r} is not allowed: it "
                f"must equal robot.control_period_s = {self.robot.control_period_s!r} (the "
                "speed governor ticks with the controller)"
            )
        # Remark 5: the reference must be trackable within E_max.
        self.msea.check_reference_speed(self.robot.mass_kg, self.reference.max_speed_m_per_s)

    def _apply_body_region(self) -> None:
        """k_m and E_SAFE from the obstacle's region, as ``body_region`` asks."""
        region = self.obstacle.region
        if region is None:
            return
        options = self.body_region
        if options.contact_stiffness and self.contact.stiffness_N_per_m != region.stiffness_N_per_m:
            contact = dataclasses.replace(self.contact, stiffness_N_per_m=region.stiffness_N_per_m)
            object.__setattr__(self, "contact", contact)
        if options.safe_energy and self.msea.safe_energy_J != region.safe_energy_J:
            msea = dataclasses.replace(self.msea, safe_energy_J=region.safe_energy_J)
            object.__setattr__(self, "msea", msea)

    @property
    def transient_force_limit_N(self) -> float | None:
        """The ISO/TS 15066 transient force limit F_T of the obstacle's region (N), or None."""
        region = self.obstacle.region
        return None if region is None else region.transient_force_N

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


class ScenarioError(ValueError):
    """A refused scenario value: where it is, what it was and what is allowed.

    ``str(error)`` is ``"<key path or file>: <value>: <what is allowed>"``,
    the line the command line prints after ``error:``.

    Attributes:
        key: the dotted key path (e.g. ``robot.mass_kg``) or the file name.
        value: the refused value, as written in the message.
        allowed: what would be accepted.
    """

    def __init__(self, key: str, value: str, allowed: str):
        super().__init__(f"{key}: {value}: {allowed}")
        self.key = key
        self.value = value
        self.allowed = allowed


# "name = value is out of range: it must be ..." (msea_drake.core.validation).
_VALIDATION_MESSAGE = re.compile(
    r"^(?P<name>[A-Za-z_][\w.\[\]]*) = (?P<value>.*?)"
    r" (?:is (?:out of range|not allowed): (?P<allowed>.*)|(?P<violation>violates .*))$",
    re.DOTALL,
)

# A YAML 1.1 loader reads 1e3 or 2E-3 (no dot) as a string: accept such
# number-like strings for float fields, and only those.
_NUMBER_TEXT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def _scenario_error(error: ValueError, path: str) -> ScenarioError:
    """Re-words a parameter class's ValueError with its full key path."""
    if isinstance(error, ScenarioError):
        return error
    text = str(error)
    match = _VALIDATION_MESSAGE.match(text)
    if match is None:
        return ScenarioError(path or "scenario", "?", text)
    name = match["name"]
    # Sections validate bare names ("mass_kg") or already dotted ones
    # ("contact.stiffness_N_per_m", relative to the scenario).
    if path and "." not in name:
        key = f"{path}.{name}"
    elif path and not name.startswith(path.split(".")[0] + "."):
        key = f"{path}.{name}"
    elif not path and "." not in name:
        # A cross-section check of Scenario names a section's field.
        matches = [key for key in _leaf_paths(Scenario) if key.rsplit(".", 1)[-1] == name]
        key = matches[0] if len(matches) == 1 else name
    else:
        key = name
    allowed = match["allowed"] or match["violation"]
    if allowed.startswith("it "):
        allowed = allowed[3:]
    return ScenarioError(key, match["value"], allowed)


def _leaf_paths(cls, prefix: str = "") -> list[str]:
    """Dotted paths of every leaf field of a (nested) dataclass."""
    paths = []
    for field in dataclasses.fields(cls):
        expected = _field_types(cls)[field.name]
        if dataclasses.is_dataclass(expected):
            paths += _leaf_paths(expected, f"{prefix}{field.name}.")
        elif field.init:
            paths.append(f"{prefix}{field.name}")
    return paths


def _shown(value) -> str:
    """A refused YAML value as the user wrote it (null, true, 'heavy', [1, 2])."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def _leaf_value(expected, value, key: str):
    """Checks one YAML leaf against its field type (bool is not a number)."""
    is_number = isinstance(value, int | float) and not isinstance(value, bool)
    optional = typing.get_origin(expected) in (typing.Union, types.UnionType) and type(
        None
    ) in typing.get_args(expected)
    if optional:
        if value is None:
            return None
        expected = next(arg for arg in typing.get_args(expected) if arg is not type(None))
    if expected is float:
        if isinstance(value, str) and _NUMBER_TEXT.match(value.strip()):
            return float(value)
        if not is_number:
            allowed = "must be a number or null" if optional else "must be a number"
            raise ScenarioError(key, _shown(value), allowed)
        return float(value)
    if expected is int:
        if not is_number or (isinstance(value, float) and not value.is_integer()):
            raise ScenarioError(key, _shown(value), "must be an integer")
        return int(value)
    if expected is str:
        if not isinstance(value, str):
            raise ScenarioError(key, _shown(value), "must be a string")
        return value
    if expected is bool:
        if not isinstance(value, bool):
            raise ScenarioError(key, _shown(value), "must be true or false")
        return value
    return value


def _from_data(cls, data, path: str):
    """Builds a (nested) frozen dataclass from YAML data.

    Refuses unknown keys, values of the wrong type (a list, a mapping, null,
    a bool or a word where a number belongs) and out-of-range values, each
    with a :class:`ScenarioError` naming the full key path.
    """
    if not isinstance(data, dict):
        raise ScenarioError(
            path or "scenario",
            _shown(data),
            f"must be a mapping with the keys of {cls.__name__}",
        )
    types_by_name = _field_types(cls)
    names = [field.name for field in dataclasses.fields(cls) if field.init]
    unknown = sorted(str(key) for key in set(data) - set(names))
    if unknown:
        where = f"{path}.{unknown[0]}" if path else unknown[0]
        raise ScenarioError(where, "unknown key", f"the allowed keys here are {names}")
    kwargs = {}
    for key, value in data.items():
        expected = types_by_name[key]
        child = f"{path}.{key}" if path else key
        item_type = _tuple_item_type(expected)
        if dataclasses.is_dataclass(expected):
            value = _from_data(expected, value, child)
        elif item_type is not None:
            if not isinstance(value, list):
                raise ScenarioError(child, _shown(value), "must be a list of mappings")
            value = tuple(
                _from_data(item_type, item, f"{child}[{index}]") for index, item in enumerate(value)
            )
        else:
            value = _leaf_value(expected, value, child)
        kwargs[key] = value
    try:
        return cls(**kwargs)
    except ValueError as error:
        raise _scenario_error(error, path) from error


def scenario_from_yaml(text: str) -> Scenario:
    """A Scenario from YAML text (keys as in the dataclasses).

    Raises:
        ScenarioError: (a ValueError) on malformed YAML, unknown keys or
            invalid values, naming the key path.
    """
    try:
        data = yaml_load_data(text)
    except Exception as error:  # The YAML parser's own error types vary.
        first_line = str(error).strip().splitlines()[0] if str(error).strip() else repr(error)
        raise ScenarioError("scenario", first_line, "must be valid YAML") from error
    if data is None:
        data = {}
    return _from_data(Scenario, data, "")


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Loads a scenario YAML file (None: the packaged paper scenario).

    Raises:
        ScenarioError: (a ValueError) for a missing or unreadable file, or
            on malformed YAML, unknown keys or invalid values (validated at
            load); a YAML error names the file, a value error its key path.
    """
    if path is None:
        text = resources.files("msea_drake.scenarios").joinpath("paper.yaml").read_text()
        return scenario_from_yaml(text)
    file = Path(path)
    if file.is_dir():
        raise ScenarioError(str(file), "a directory", "must be a scenario YAML file")
    try:
        text = file.read_text()
    except FileNotFoundError as error:
        raise ScenarioError(str(file), "no such file", "must be a scenario YAML file") from error
    except (OSError, UnicodeDecodeError) as error:
        raise ScenarioError(
            str(file), type(error).__name__, "must be a readable UTF-8 scenario YAML file"
        ) from error
    try:
        return scenario_from_yaml(text)
    except ScenarioError as error:
        if error.key == "scenario":
            raise ScenarioError(str(file), error.value, error.allowed) from error
        raise


def _yaml_scalar(value) -> str:
    """One value as YAML that yaml_load_data reads back to the same value."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value != value:
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        text = repr(value)
        # YAML 1.1 needs a dot in a float with an exponent (1e-05 would be
        # read as a string).
        if "e" in text and "." not in text:
            mantissa, exponent = text.split("e")
            text = f"{mantissa}.0e{exponent}"
        return text
    return json.dumps(str(value))  # a double-quoted YAML string


def scenario_to_yaml(scenario: Scenario) -> str:
    """Every field of a scenario as YAML that :func:`scenario_from_yaml` reads back.

    ``scenario_from_yaml(scenario_to_yaml(s)) == s`` for any valid scenario;
    derived (non-init) fields are left out.
    """
    lines = []

    def emit(obj, indent):
        for field in dataclasses.fields(obj):
            if not field.init:
                continue
            value = getattr(obj, field.name)
            pad = "  " * indent
            if dataclasses.is_dataclass(value):
                lines.append(f"{pad}{field.name}:")
                emit(value, indent + 1)
            elif isinstance(value, tuple) and all(dataclasses.is_dataclass(v) for v in value):
                # A list of sections (extra_obstacles): "- " items.
                if not value:
                    lines.append(f"{pad}{field.name}: []")
                    continue
                lines.append(f"{pad}{field.name}:")
                for item in value:
                    start = len(lines)
                    emit(item, indent + 2)
                    first = lines[start]
                    lines[start] = f"{pad}  - {first.lstrip()}"
            else:
                lines.append(f"{pad}{field.name}: {_yaml_scalar(value)}")

    emit(scenario, 0)
    return "\n".join(lines) + "\n"


def scenario_to_dict(scenario: Scenario) -> dict:
    """A JSON-ready dict of every field (for summary.json)."""
    return dataclasses.asdict(scenario)
