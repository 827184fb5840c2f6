"""Parameters of the robot and of the three controllers (IC, SEA, MSEA).

Each container is a frozen dataclass that validates itself at construction:
a bad value raises ``ValueError`` naming the parameter, its value and the
allowed range. Defaults are the Section V values of the paper plus the
choices of docs/interpretation.md for what the paper leaves
unstated.
"""

import dataclasses
import math

from msea_drake.core.braking_plan import BRAKING_PLAN_MODES
from msea_drake.core.fsm import StageSwitchingParams
from msea_drake.core.iso15066 import BODY_REGION_TABLE
from msea_drake.core.validation import (
    require_choice,
    require_finite,
    require_in_range,
    require_non_negative,
    require_positive,
)

STIFFNESS_RAMP_TARGETS = ("handover", "handover_closing", "contact_stiffness")
#: Stage III's response to a person who pushes (``msea_drake.core.push``).
PUSH_RESPONSES = ("paper", "yield")


@dataclasses.dataclass(frozen=True)
class RobotLimits:
    """The slider robot's mass and force limit, the jerk limit and control rate.

    The controllers do not read ``mass_kg`` or ``max_force_N``: every tick they
    receive the effective mass m_u and the force limit F_m,u along the
    contact axis (``msea_drake.core.controllers.ControllerInput``). On the
    paper's 1-DOF slider the projection is the identity, so the scene passes
    these two values; an arm scene computes them per tick
    (``msea_drake.core.projection``).

    Attributes:
        mass_kg: m_R > 0 of the slider (eq. 1).
        max_force_N: F_m > 0 of the slider's actuator, |F_C| <= F_m.
        max_jerk_m_per_s3: j_m > 0, the jerk limit of rapid braking (Fig. 4)
            and of the Stage II profile (eq. 16).
        control_period_s: T_R > 0, the controller's sampling time (eq. 9).
    """

    mass_kg: float = 1.0
    max_force_N: float = 100.0
    max_jerk_m_per_s3: float = 1000.0
    control_period_s: float = 1e-3

    def __post_init__(self):
        require_positive("mass_kg", self.mass_kg)
        require_positive("max_force_N", self.max_force_N)
        require_positive("max_jerk_m_per_s3", self.max_jerk_m_per_s3)
        require_in_range("control_period_s", self.control_period_s, 0.0, 1.0, low_inclusive=False)

    @property
    def max_acceleration_m_per_s2(self) -> float:
        """a_m = F_m / m_R of the slider, eq. (8)."""
        return self.max_force_N / self.mass_kg


@dataclasses.dataclass(frozen=True)
class ImpedanceGains:
    """Constant impedance control (IC), eq. (4).

    Attributes:
        stiffness_N_per_m: k_0 >= 0 (Section V: 100).
        damping_N_s_per_m: b_0 >= 0 (Section V: 20).
    """

    stiffness_N_per_m: float = 100.0
    damping_N_s_per_m: float = 20.0

    def __post_init__(self):
        require_non_negative("stiffness_N_per_m", self.stiffness_N_per_m)
        require_non_negative("damping_N_s_per_m", self.damping_N_s_per_m)


@dataclasses.dataclass(frozen=True)
class SeaLimits:
    """Energy- and power-limited impedance control of [14] (the SEA baseline).

    The energy law (eq. 12/20 form) and the power law (eq. 21 form) are active
    at all times, with no stages and no perception.

    Attributes:
        stiffness_N_per_m: nominal k_0 > 0 (Section V: 100).
        energy_limit_J: E limit > 0 (Section V: 3 J, from HIC [11]).
        power_limit_W: P limit > 0 (Section V: 5 W).
    """

    stiffness_N_per_m: float = 100.0
    energy_limit_J: float = 3.0
    power_limit_W: float = 5.0

    def __post_init__(self):
        require_positive("stiffness_N_per_m", self.stiffness_N_per_m)
        require_positive("energy_limit_J", self.energy_limit_J)
        require_positive("power_limit_W", self.power_limit_W)


@dataclasses.dataclass(frozen=True)
class MseaParams:
    """The multi-stage energy-aware controller (Section IV).

    Attributes:
        free_motion_stiffness_N_per_m: k_M > 0, Stage I nominal (eq. 12).
        contact_stiffness_N_per_m: k_0 in (0, k_M], Stage III nominal (eq. 20).
        max_energy_J: E_max > E_SAFE, Stage I energy limit (eq. 12).
        safe_energy_J: E_SAFE > 0, Stage II target (eq. 14) and Stage III limit
            (eq. 20).
        safe_power_W: P_SAFE > 0, Stage III power limit (eq. 21).
        damping_saturation_N_s_per_m: b_sat > 0 of Remark 7.
        initial_tank_state: s(0) > 0; H(0) = s(0)^2 / 2 (eq. 23).
        min_tank_energy_J: eps in (0, H(0)) (eq. 23).
        max_tank_energy_J: H_max, the tank's capacity (J), finite and >= H(0);
            None (default) means H(0) (12.5 J with the default s(0) = 5): the
            tank never holds more than it started with. The tank level stays
            in [0, H_max] for any input (``msea_drake.core.tank``).
        min_braking_time_s: >= 0; the eq. (17) stiffness ramp lasts at least
            this long even if the braking profile is shorter.
        stiffness_blend_time_s: >= 0; after a stage switch the stiffness may
            rise towards the new stage's nominal value only linearly over this
            time, so the force has no step (decreases apply at once: they are
            the safe direction).
        braking_plan_mode: "exact" (default) or "literal" (eq. 15), see
            ``msea_drake.core.braking_plan``.
        stiffness_ramp_target: "handover" (default: ramp to the eq. 20
            stiffness at the current state), "handover_closing" (eq. 20
            while the robot closes in, k_0 while it moves away: for an
            obstacle that retreats after a contact, as in Section V) or
            "contact_stiffness" (literal eq. 17: ramp to k_0).
        proximity_energy_range_m: >= 0; 0 (default): Stage I keeps E_max
            whatever the distance (eq. 12 as printed). > 0: Remark 5's
            exteroception-adjusted limit, E_I = E_SAFE + (E_max - E_SAFE)
            min(1, dbar / range): the energy Stage I may store falls
            linearly to E_SAFE as the perceived distance dbar closes, so a
            return to Stage I near a person cannot spring the robot back
            into them (docs/interpretation.md, "Stage I near a person").
        push_response: "paper" (eqs. 19-21 as printed) or "yield" (an
            extension, ``msea_drake.core.push``: the retreat a person
            causes does not stretch the spring, the force toward the person
            is at most sqrt(2 k_0 E_SAFE), motion away is damped at k_0 and
            not power-capped; docs/interpretation.md, "A person who
            pushes").
        push_memory_s: in [0, 10]; with "yield", a Stage III stay that
            begins within this time (s) of the last one (with no Stage II
            braking plan in between) keeps its yield offset: a flickering
            contact goes on yielding.
        keep_out_regions: the ISO/TS 15066 body regions no contact may reach
            (names of ``msea_drake.core.iso15066.BODY_REGION_TABLE``); default
            the skull, the face and the neck, for which ISO/TS 15066 permits
            no transient contact. Where the critical obstacle stands for one
            of them, MSEA uses ``keep_out_energy_J`` in place of E_SAFE: the
            Stage II plan (eqs. 14-16) brakes to rest over D = dbar - d_O,
            so the robot stops at the obstacle's bubble; eq. (17) ramps to
            eq. (20)'s hand-over stiffness at that energy, so it does not
            push on (docs/interpretation.md, "Keep-out parts"). Empty: every
            part is budgeted E_SAFE, as in the paper.
        keep_out_energy_J: the energy (J) in (0, E_SAFE] MSEA allows along u
            toward a keep-out part; 1 mJ (0.03 m/s at 2 kg; an eq. (20)
            force of sqrt(2 k_0 E) = 1.4 N at k_0 = 1000 N/m).
        contact_speed_limit_m_per_s: v_c (m/s) in (0, 10], or None (the
            paper's law: no limit). An extension (docs/interpretation.md,
            "The contact speed limit"): in Stages II and III, once the
            robot closes in faster than v_c along u, MSEA brakes the excess
            (``laws.residual_braking_damping_N_s_per_m`` with the lesser of
            the E_SAFE speed sqrt(2 E_SAFE / m_u) and v_c). Eq. (20) bounds
            the energy a contact starts with, and at an effective mass below
            2 E_SAFE / v_c^2 the same energy is a faster touch; this bounds
            the speed as well.
        switching: Remark 8 thresholds for the FSM.
    """

    free_motion_stiffness_N_per_m: float = 400.0
    contact_stiffness_N_per_m: float = 100.0
    max_energy_J: float = 10.0
    safe_energy_J: float = 1.0
    safe_power_W: float = 0.5
    damping_saturation_N_s_per_m: float = 200.0
    initial_tank_state: float = 5.0
    min_tank_energy_J: float = 0.1
    max_tank_energy_J: float | None = None
    min_braking_time_s: float = 0.05
    stiffness_blend_time_s: float = 0.2
    braking_plan_mode: str = "exact"
    stiffness_ramp_target: str = "handover"
    proximity_energy_range_m: float = 0.0
    push_response: str = "paper"
    push_memory_s: float = 0.2
    keep_out_regions: tuple[str, ...] = ("skull", "face", "neck")
    keep_out_energy_J: float = 0.001
    contact_speed_limit_m_per_s: float | None = None
    switching: StageSwitchingParams = dataclasses.field(default_factory=StageSwitchingParams)

    def __post_init__(self):
        k_M = require_positive("free_motion_stiffness_N_per_m", self.free_motion_stiffness_N_per_m)
        require_in_range(
            "contact_stiffness_N_per_m",
            self.contact_stiffness_N_per_m,
            0.0,
            k_M,
            low_inclusive=False,
        )
        E_safe = require_positive("safe_energy_J", self.safe_energy_J)
        E_max = require_finite("max_energy_J", self.max_energy_J)
        if E_max <= E_safe:
            raise ValueError(
                f"max_energy_J = {E_max!r} is out of range: it must be > safe_energy_J = "
                f"{E_safe!r} (E_SAFE < E_max, eq. 19)"
            )
        require_positive("safe_power_W", self.safe_power_W)
        require_positive("damping_saturation_N_s_per_m", self.damping_saturation_N_s_per_m)
        s0 = require_positive("initial_tank_state", self.initial_tank_state)
        H0 = 0.5 * s0 * s0
        require_in_range(
            "min_tank_energy_J",
            self.min_tank_energy_J,
            0.0,
            H0,
            low_inclusive=False,
            high_inclusive=False,
        )
        if self.max_tank_energy_J is not None:
            require_in_range("max_tank_energy_J", self.max_tank_energy_J, H0, math.inf)
        require_non_negative("min_braking_time_s", self.min_braking_time_s)
        require_non_negative("stiffness_blend_time_s", self.stiffness_blend_time_s)
        require_choice("braking_plan_mode", self.braking_plan_mode, BRAKING_PLAN_MODES)
        require_choice("stiffness_ramp_target", self.stiffness_ramp_target, STIFFNESS_RAMP_TARGETS)
        require_in_range("proximity_energy_range_m", self.proximity_energy_range_m, 0.0, 100.0)
        require_choice("push_response", self.push_response, PUSH_RESPONSES)
        require_in_range("push_memory_s", self.push_memory_s, 0.0, 10.0)
        regions = tuple(row.name for row in BODY_REGION_TABLE)
        if isinstance(self.keep_out_regions, str) or not all(
            name in regions for name in self.keep_out_regions
        ):
            raise ValueError(
                f"keep_out_regions = {self.keep_out_regions!r} is not allowed: it must be a "
                f"list of body regions among {regions}"
            )
        object.__setattr__(self, "keep_out_regions", tuple(self.keep_out_regions))
        require_in_range(
            "keep_out_energy_J", self.keep_out_energy_J, 0.0, E_safe, low_inclusive=False
        )
        if self.contact_speed_limit_m_per_s is not None:
            require_in_range(
                "contact_speed_limit_m_per_s",
                self.contact_speed_limit_m_per_s,
                0.0,
                10.0,
                low_inclusive=False,
            )
        if not isinstance(self.switching, StageSwitchingParams):
            raise ValueError(
                f"switching = {self.switching!r} is not allowed: it must be a StageSwitchingParams"
            )

    @property
    def initial_tank_energy_J(self) -> float:
        """H(0) = s(0)^2 / 2, in J."""
        return 0.5 * self.initial_tank_state**2

    @property
    def tank_capacity_J(self) -> float:
        """H_max, the tank's capacity in J (``max_tank_energy_J``, or H(0))."""
        if self.max_tank_energy_J is None:
            return self.initial_tank_energy_J
        return self.max_tank_energy_J

    def check_reference_speed(self, mass_kg: float, max_reference_speed_m_per_s: float) -> None:
        """Remark 5: refuses a scenario whose reference cannot respect E_max.

        Remark 5 is read as 1/2 m_R max|xdot_V|^2 < E_max: a reference faster
        than that cannot be tracked in Stage I without hitting the energy cap.

        Args:
            mass_kg: m_R.
            max_reference_speed_m_per_s: max |xdot_V| over the run.

        Raises:
            ValueError: when the condition is violated.
        """
        mass_kg = require_positive("mass_kg", mass_kg)
        speed = require_finite("max_reference_speed_m_per_s", max_reference_speed_m_per_s)
        kinetic_J = 0.5 * mass_kg * speed * speed
        if kinetic_J >= self.max_energy_J:
            raise ValueError(
                f"max_energy_J = {self.max_energy_J!r} violates Remark 5: the reference's "
                f"kinetic energy 1/2 m_R max|xdot_V|^2 = {kinetic_J:.6g} J must be < max_energy_J "
                f"(max |xdot_V| = {speed:.6g} m/s, m_R = {mass_kg:.6g} kg)"
            )
