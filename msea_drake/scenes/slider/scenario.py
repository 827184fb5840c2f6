"""The slider's scenario: typed configuration, loadable from YAML.

A :class:`Scenario` describes one experiment on the 1-DOF slider: robot, reference, moving
obstacle, contact, range sensor and the parameters of the three controllers.
Its sections *are* the validated, frozen core parameter objects
(:class:`~msea_drake.core.params.RobotLimits`,
:class:`~msea_drake.core.params.MseaParams`, ...), so every value is checked
once, at construction, and a bad one raises ``ValueError`` naming it.
:func:`load_scenario` reads YAML whose keys are the dataclass fields (unknown
keys are refused; ``msea_drake.config`` is the loader every scene shares);
``msea_drake/scenarios/paper.yaml`` holds the Section V values. What the
MSEA stack reads of it is :meth:`Scenario.stack_config`.
"""

import dataclasses
import functools
import math
from pathlib import Path

from msea_drake.config import (
    ScenarioError,
    _field_types,
    config_from_yaml,
    load_config,
    scenario_to_dict,
    scenario_to_yaml,
    with_values,
)
from msea_drake.controllers.registry import SLIDER_OFFERS, names_for
from msea_drake.core.bubble import ObstacleBubbleParams
from msea_drake.core.contact import CONTACT_MODELS, DISCRETE_CONTACT_APPROXIMATIONS
from msea_drake.core.estimator import EstimatorParams
from msea_drake.core.iso15066 import BODY_REGIONS, BodyRegion, body_region
from msea_drake.core.metric import SafetyMetricParams
from msea_drake.core.params import ImpedanceGains, MseaParams, RobotLimits, SeaLimits
from msea_drake.core.sinusoid import Sinusoid
from msea_drake.core.ssm import SsmParams
from msea_drake.core.validation import (
    require_choice,
    require_finite,
    require_in_range,
    require_int_at_least,
    require_non_negative,
    require_positive,
)
from msea_drake.stack_config import CONTROLLER_FACTORIES, SensorConfig, StackConfig

# The loader's and the stack's names a slider user reaches for, from one place.
__all__ = [
    "CONTROLLER_FACTORIES",
    "CONTROLLER_NAMES",
    "BodyRegionOptions",
    "ContactConfig",
    "ObstacleConfig",
    "Scenario",
    "ScenarioError",
    "SensorConfig",
    "load_scenario",
    "scenario_from_yaml",
    "scenario_to_dict",
    "scenario_to_yaml",
]


#: The controllers the slider runs, in table order: those of the controller
#: table (``msea_drake.controllers.registry``) whose needs the slider offers,
#: every one but PFL. PFL caps the speed at the transient speed of the body
#: region in reach, and the paper's obstacle stands for no body region
#: (``obstacle.body_region`` is null in Section V): there PFL would be IC run
#: twice.
CONTROLLER_NAMES = names_for(SLIDER_OFFERS)

#: Range of ``obstacle.mass_kg`` (kg): every ISO/TS 15066 body region
#: (0.6-40 kg) and heavier objects, where the obstacle's PD still follows
#: its path; see ``ObstacleConfig``.
OBSTACLE_MIN_MASS_KG = 0.01
OBSTACLE_MAX_MASS_KG = 1000.0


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
        # The stiff PD (1e7 N/m) moves the obstacle along its path alike from
        # 0.01 to 1e4 kg (IC's peak force within 0.2 % on Section V); far
        # outside it the run changes and Drake fails (its solver below ~1e-300
        # kg, its parser's inertia check above ~4e186 kg).
        require_in_range(
            "obstacle.mass_kg", self.mass_kg, OBSTACLE_MIN_MASS_KG, OBSTACLE_MAX_MASS_KG
        )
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
        if self.sensor.kind == "depth_camera" and not self.sensor.camera.is_placed:
            # The default placement needs an arm's sweep and a person's path.
            raise ValueError(
                "sensor.camera.position_m = None is not allowed on the slider: give "
                "sensor.camera.position_m and target_m (only the arm places its camera)"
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
    def stack(self) -> StackConfig:
        """What the MSEA stack reads of this scenario (built once)."""
        return StackConfig(
            robot=self.robot,
            sensor=self.sensor,
            estimator=self.estimator,
            bubbles=tuple(obstacle.bubble for obstacle in self.obstacles),
            ic=self.ic,
            sea=self.sea,
            msea=self.msea,
            ssm=self.ssm,
        )

    def stack_config(self) -> StackConfig:
        """:attr:`stack` (the call every scene's scenario offers)."""
        return self.stack

    @property
    def metric(self) -> SafetyMetricParams:
        """What eq. (7) needs for the first obstacle (``stack.metric``)."""
        return self.stack.metric

    @property
    def obstacles(self) -> tuple[ObstacleConfig, ...]:
        """Every obstacle, the first one (``obstacle``) first."""
        return (self.obstacle, *self.extra_obstacles)

    def obstacle_metrics(self, count: int | None = None) -> tuple[SafetyMetricParams, ...]:
        """Eq. (7)'s parameters per obstacle (``stack.obstacle_metrics``)."""
        return self.stack.obstacle_metrics(count)

    def make_controller(self, name: str):
        """The core controller named ``name`` (``stack.make_controller``)."""
        return self.stack.make_controller(name)

    def with_values(self, values: dict) -> "Scenario":
        """A copy with some fields changed, by dotted path.

        Args:
            values: e.g. ``{"seed": 3, "msea.max_energy_J": 20.0}``.

        Raises:
            ValueError: for an unknown path or an invalid result.
        """
        return with_values(self, values)


def scenario_from_yaml(text: str) -> Scenario:
    """A Scenario from YAML text (keys as in the dataclasses; ``extends`` allowed).

    Raises:
        ScenarioError: (a ValueError) on malformed YAML, unknown keys or
            invalid values, naming the key path.
    """
    return config_from_yaml(Scenario, text)


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Loads a slider scenario file (None: the shipped paper scenario).

    Args:
        path: a YAML file, or a shipped scenario's name (``paper``).

    Raises:
        ScenarioError: (a ValueError) for a missing or unreadable file, or
            on malformed YAML, unknown keys or invalid values (validated at
            load); a YAML error names the file, a value error its key path.
    """
    return load_config(Scenario, path, "paper.yaml", prefix="paper")
