"""The three controllers compared in Section V, as pure per-tick step functions.

``ImpedanceController`` (IC, eq. 4), ``SeaController`` (energy- and
power-limited impedance control of [14]) and ``MseaController`` (the paper's
multi-stage energy-aware controller, Section IV) share one state layout,
:class:`ControllerState`, and one step signature, so the Drake adapter
(``msea_drake.systems.controller``) and a real control loop can swap them.

A step takes the state after the previous tick and the measurements of this
tick and returns the new state and the force to hold over the next control
period (zero-order hold).

The laws act along one direction, the *contact axis* u. Every tick the
caller passes the axis quantities in :class:`ControllerInput`: the position
and velocity along u (approach positive), the reference along u, the
effective mass m_u and the force limit F_m,u along it. For the paper's slider
u is +x and the projection is the identity (m_u = m_R, F_m,u = F_m); for an
arm ``msea_drake.core.projection`` computes them from the Jacobian at the
closest point. No controller reads a constant robot mass: eq. (8) becomes
a_m = F_m,u / m_u per tick.

MSEA details (see docs/interpretation.md):

- Stage I: eqs. (12)-(13). Stage II: eqs. (14)-(18) with Remark 7, planned
  once at entry by :func:`msea_drake.core.braking_plan.plan_braking`.
  Stage III: eqs. (19)-(21) and the energy tank, eqs. (22)-(24), which
  integrates only in Stage III and keeps its level in between.
- The stage is an input (decided by the FSM, Remark 8). The controller notices
  a switch by comparing it with the stage it applied last tick.
- After any switch the stiffness may rise towards the new stage's nominal
  value only linearly over ``stiffness_blend_time_s``; decreases apply at once.
  Entering Stage I or III, the damping may fall from its value at the switch
  only linearly over the same time (more damping only dissipates, so eq. 21's
  power cap and the tank still hold), so leaving the Stage II arrival damping
  does not step the force.
- Stage II arrival: once the braking profile has ended, while the robot is
  still closing in, eq. (18) goes on with the profile's final force
  F_Cp(T) = 0, floored at critical damping: b = max(b_crit, (k e) / v)
  (Remark 7 saturation), so the spring cannot speed the approach up again
  and contact starts at the lowest closing speed the plan reached. Holding
  the last profile tick's b instead brakes on (measured on the paper
  scenario: peak F_I 6.2 N instead of 7.6 N) but lags the reference more
  (free-motion RMSE 0.1656 m instead of 0.1639 m); blending into critical
  damping, the earlier reading, let the spring pull the robot in at 0.45 m/s
  (9.7 N, RMSE 0.1625 m).
- Stage II ramp target (eq. 17): by default the hand-over stiffness (eq. 20
  now). The option "handover_closing", which the paper scenario uses, keeps
  it while the robot closes in and ramps to k_0 as eq. (17) is written while
  it moves away (the return after a contact with an obstacle that retreats).
  On the paper scenario this restores the tracking the slower arrival cost
  (free-motion RMSE 0.1611 m instead of 0.1639 m; peak force and impulse
  unchanged); on the arm, whose human keeps coming, it raised the Stage III
  energy to 1.12 E_SAFE, so it is not the default.
- Stage III yield (``MseaParams.push_response = "yield"``, an extension for
  a person who pushes; default "paper", eqs. 19-21 as printed): the retreat
  the person causes does not stretch the spring (a ratchet on its anchor),
  the force toward the person is at most sqrt(2 k_0 E_SAFE), and motion
  away from them is damped at k_0 without the P_SAFE cap
  (``msea_drake.core.push``).
- Non-finite measurements take the safe side: a non-finite position,
  velocity, time, effective mass or force limit (or a non-positive mass or
  limit) gives zero force; a non-finite reference gives pure damping; an
  unknown stage command is applied as Stage III.
"""

import dataclasses
import math
from typing import NamedTuple, Protocol

from msea_drake.core import laws, push, tank
from msea_drake.core.braking_plan import BrakingPlan, plan_braking
from msea_drake.core.fsm import Stage
from msea_drake.core.params import ImpedanceGains, MseaParams, RobotLimits, SeaLimits

# The list of controller names, their factories and plot styles are the
# controller table, ``msea_drake.controllers.registry`` (docs/controllers.md).

#: Stage value reported by controllers that have no stages (IC, SEA).
NO_STAGE = 0

# The stages as plain ints for the per-tick comparisons (an IntEnum member
# look-up goes through the enum class every time; the values compare equal).
_FREE_MOTION = int(Stage.FREE_MOTION)
_COLLISION_EXPECTED = int(Stage.COLLISION_EXPECTED)
_AT_CONTACT = int(Stage.AT_CONTACT)


class ControllerState(NamedTuple):
    """Everything a controller carries from one tick to the next.

    Attributes:
        stage: the stage applied last tick (0 for IC / SEA).
        stage_entry_time_s: when the current stage began.
        stiffness_at_switch_N_per_m: applied k just before that switch.
        damping_at_switch_N_s_per_m: applied b just before that switch.
        force_N: F_C held since the last tick.
        stiffness_N_per_m: k applied last tick.
        damping_N_s_per_m: b applied last tick.
        position_m: x_R at the last tick (for the tank's exact work).
        tank_energy_J: H(s).
        plan_active: 1.0 while a Stage II braking plan exists, else 0.0.
        plan_initial_deceleration_m_per_s2: see BrakingPlan.
        plan_deceleration_m_per_s2: a*.
        plan_ramp_up_s: dt1.
        plan_plateau_s: dt2.
        plan_ramp_down_s: dt3.
        ramp_duration_s: duration T of the eq. (17) stiffness ramp.
        initialized: 0.0 before the first tick.

    In Stage III there is no plan (``plan_active`` = 0), and the Stage III
    yield law (``push_response = "yield"``, ``msea_drake.core.push``) keeps
    its anchor offset delta (m) in ``plan_plateau_s``, the position (m) of
    its last Stage III tick in ``plan_ramp_up_s`` and -(1 + t) with t that
    tick's time (s) in ``plan_ramp_down_s`` (see :data:`YIELD_OFFSET_FIELD`;
    a plan's ramp time is never negative, so a Stage II plan in between
    erases the marker): the layout stays the one SSM shares.
    """

    stage: float = NO_STAGE
    stage_entry_time_s: float = 0.0
    stiffness_at_switch_N_per_m: float = 0.0
    damping_at_switch_N_s_per_m: float = 0.0
    force_N: float = 0.0
    stiffness_N_per_m: float = 0.0
    damping_N_s_per_m: float = 0.0
    position_m: float = 0.0
    tank_energy_J: float = 0.0
    plan_active: float = 0.0
    plan_initial_deceleration_m_per_s2: float = 0.0
    plan_deceleration_m_per_s2: float = 0.0
    plan_ramp_up_s: float = 0.0
    plan_plateau_s: float = 0.0
    plan_ramp_down_s: float = 0.0
    ramp_duration_s: float = 0.0
    initialized: float = 0.0


#: Number of floats in a ControllerState (its Drake discrete-state size).
CONTROLLER_STATE_SIZE = len(ControllerState._fields)
_FORCE = ControllerState._fields.index("force_N")
_TANK = ControllerState._fields.index("tank_energy_J")
_INITIALIZED = ControllerState._fields.index("initialized")
# The four fields _after_tick writes must follow force_N in this order.
assert ControllerState._fields[_FORCE:_TANK] == (
    "force_N",
    "stiffness_N_per_m",
    "damping_N_s_per_m",
    "position_m",
)
_new_state = ControllerState._make
#: The field that holds the Stage III yield law's anchor offset delta (m):
#: a Stage II plan field, unused in Stage III (ControllerState's doc).
YIELD_OFFSET_FIELD = "plan_plateau_s"
#: The field that holds -(1 + t), t the yield law's last Stage III tick (s).
YIELD_TIME_FIELD = "plan_ramp_down_s"
#: The field that holds the position along u (m) at that tick.
YIELD_POSITION_FIELD = "plan_ramp_up_s"


class ControlOutput(NamedTuple):
    """What a controller commands for the next period, and why.

    Attributes:
        force_N: F_C.
        stiffness_N_per_m: k.
        damping_N_s_per_m: b.
        total_energy_J: E_tot with the applied k, eq. (5).
        power_W: P_c = F_C xdot_R, eq. (6).
        tank_energy_J: H(s) (0 for controllers without a tank).
    """

    force_N: float
    stiffness_N_per_m: float
    damping_N_s_per_m: float
    total_energy_J: float
    power_W: float
    tank_energy_J: float


class ControllerInput(NamedTuple):
    """Measurements of one tick, along the contact axis u.

    Attributes:
        time_s: t_k (s).
        position_m: robot position along u (m; x_R on the slider). Any origin:
            only its change over one tick is used (the tank's exact work).
        velocity_m_per_s: robot velocity along u (m/s), positive towards the
            obstacle (xdot_R on the slider).
        reference_position_m: x_V along u (m), same origin as ``position_m``.
        effective_mass_kg: m_u = 1 / (J_u M^-1 J_u^T) (kg; m_R on the slider).
        max_force_N: F_m,u, the largest force the actuators can apply along
            u (N; F_m on the slider).
        stage: the FSM's stage (ignored by IC / SEA).
        available_distance_m: D = dbar - d_O (m), the room for Stage II
            braking.
        separation_distance_m: dbar = min(d_S, d_P) (m), for controllers that
            act on the separation itself (SSM).
        closing_speed_m_per_s: estimated closing speed (m/s, positive when the
            gap shrinks), for SSM and PFL.
        obstacle_index: which obstacle u points to (the FSM's critical one,
            in the scene's obstacle order), for controllers with data per
            obstacle (PFL's body regions).
    """

    time_s: float
    position_m: float
    velocity_m_per_s: float
    reference_position_m: float
    effective_mass_kg: float
    max_force_N: float
    stage: int = NO_STAGE
    available_distance_m: float = math.inf
    separation_distance_m: float = math.inf
    closing_speed_m_per_s: float = 0.0
    obstacle_index: int = 0


class Controller(Protocol):
    """What every controller offers (IC, SEA, MSEA, and your own).

    ``step`` is a pure function of (state, inputs): the caller keeps the
    state (a Drake Context, or a variable in a real control loop).
    """

    #: True when the controller reads ``ControllerInput.stage`` (MSEA). A
    #: controller may also set ``reads_decision = True`` to receive the FSM's
    #: distances and closing speed without having stages (SSM); by default
    #: adapters take ``has_stages`` for it.
    has_stages: bool

    def initial_state(self) -> ControllerState:
        """The state before the first tick."""
        ...

    def step(
        self, state: ControllerState, inputs: ControllerInput
    ) -> tuple[ControllerState, ControlOutput]:
        """One control tick: the new state and the output to hold."""
        ...


def slider_input(
    robot: RobotLimits,
    time_s: float,
    position_m: float,
    velocity_m_per_s: float,
    reference_position_m: float,
    stage: int = NO_STAGE,
    available_distance_m: float = math.inf,
) -> ControllerInput:
    """The inputs of the paper's 1-DOF slider: the identity projection.

    On the slider the contact axis is +x, so m_u = m_R and F_m,u = F_m.

    Args:
        robot: the slider's m_R and F_m.
        time_s: t_k (s).
        position_m: x_R (m).
        velocity_m_per_s: xdot_R (m/s).
        reference_position_m: x_V (m).
        stage: the FSM's stage.
        available_distance_m: dbar - d_O (m).

    Returns:
        The ControllerInput.
    """
    return ControllerInput(
        time_s,
        position_m,
        velocity_m_per_s,
        reference_position_m,
        robot.mass_kg,
        robot.max_force_N,
        stage,
        available_distance_m,
    )


def _after_tick(
    state: ControllerState,
    force_N: float,
    stiffness_N_per_m: float,
    damping_N_s_per_m: float,
    position_m: float,
) -> ControllerState:
    """``state`` with this tick's force, k, b and position, marked initialized.

    The same as ``state._replace(force_N=..., ..., initialized=1.0)``, built
    positionally because it runs every tick (``_replace`` costs several
    times more).
    """
    return _new_state(
        (
            *state[:_FORCE],
            force_N,
            stiffness_N_per_m,
            damping_N_s_per_m,
            position_m,
            *state[_TANK:_INITIALIZED],
            1.0,
        )
    )


def _clip_force(force_N: float, max_force_N: float) -> float:
    return min(max(force_N, -max_force_N), max_force_N)


def trusted_inputs(inputs: ControllerInput) -> bool:
    """False when the tick cannot be trusted (a non-finite robot state or time,
    a mass or force limit outside (0, inf)): every controller then commands
    zero force, the safe side."""
    return (
        math.isfinite(inputs.position_m)
        and math.isfinite(inputs.velocity_m_per_s)
        and math.isfinite(inputs.time_s)
        and 0.0 < inputs.effective_mass_kg < math.inf
        and 0.0 < inputs.max_force_N < math.inf
    )


def max_stable_damping_N_s_per_m(mass_kg: float, control_period_s: float) -> float:
    """m_u / T_R: above it, damping held over one period overshoots.

    A zero-order-held damping force -b v with b T_R / m >= 2 makes the
    sampled velocity diverge; half that bound keeps the velocity from
    reversing within one period.
    """
    return mass_kg / control_period_s


class _ControllerBase:
    """Shared pieces of the three controllers."""

    has_stages = False
    has_tank = False

    def __init__(self, robot: RobotLimits):
        if not isinstance(robot, RobotLimits):
            raise ValueError(f"robot = {robot!r} is not allowed: it must be a RobotLimits")
        self.robot = robot

    def initial_state(self) -> ControllerState:
        """The state before the first tick."""
        return ControllerState()

    def _finish(
        self,
        state: ControllerState,
        inputs: ControllerInput,
        stiffness: float,
        damping: float,
        error_m: float,
        **changes,
    ) -> tuple[ControllerState, ControlOutput]:
        velocity = inputs.velocity_m_per_s
        force = _clip_force(
            laws.impedance_force_N(stiffness, damping, error_m, velocity), inputs.max_force_N
        )
        new_state = _after_tick(state, force, stiffness, damping, inputs.position_m)
        if changes:
            new_state = new_state._replace(**changes)
        output = ControlOutput(
            force,
            stiffness,
            damping,
            laws.total_energy_J(inputs.effective_mass_kg, stiffness, error_m, velocity),
            tank.finite_product(force, velocity),  # eq. (6), never inf
            new_state.tank_energy_J,
        )
        return new_state, output

    def _safe_output(self, state: ControllerState):
        """Zero force for a non-finite robot state (nothing to react to)."""
        new_state = state._replace(force_N=0.0, initialized=1.0)
        return new_state, ControlOutput(
            0.0,
            state.stiffness_N_per_m,
            state.damping_N_s_per_m,
            0.0,
            0.0,
            state.tank_energy_J,
        )

    def _max_damping(self, inputs: ControllerInput) -> float:
        return max_stable_damping_N_s_per_m(inputs.effective_mass_kg, self.robot.control_period_s)

    @staticmethod
    def _error(inputs: ControllerInput) -> float:
        if not math.isfinite(inputs.reference_position_m):
            return 0.0  # No trustworthy target: pure damping.
        return inputs.reference_position_m - inputs.position_m


class ImpedanceController(_ControllerBase):
    """Constant impedance control (IC), eq. (4), with the actuator limit."""

    def __init__(self, robot: RobotLimits, gains: ImpedanceGains = ImpedanceGains()):
        super().__init__(robot)
        if not isinstance(gains, ImpedanceGains):
            raise ValueError(f"gains = {gains!r} is not allowed: it must be an ImpedanceGains")
        self.gains = gains

    def step(self, state: ControllerState, inputs: ControllerInput):
        """One control tick; returns (new state, output)."""
        if not trusted_inputs(inputs):
            return self._safe_output(state)
        return self._finish(
            state,
            inputs,
            self.gains.stiffness_N_per_m,
            self.gains.damping_N_s_per_m,
            self._error(inputs),
        )


class SeaController(_ControllerBase):
    """Energy- and power-limited impedance control of [14] (SEA baseline).

    Stiffness: the energy law in the form of eq. (20) with the SEA energy
    limit; damping: the power law in the form of eq. (21) with the SEA power
    limit, both active at all times.
    """

    def __init__(self, robot: RobotLimits, limits: SeaLimits = SeaLimits()):
        super().__init__(robot)
        if not isinstance(limits, SeaLimits):
            raise ValueError(f"limits = {limits!r} is not allowed: it must be a SeaLimits")
        self.limits = limits

    def step(self, state: ControllerState, inputs: ControllerInput):
        """One control tick; returns (new state, output)."""
        if not trusted_inputs(inputs):
            return self._safe_output(state)
        mass = inputs.effective_mass_kg
        error = self._error(inputs)
        velocity = inputs.velocity_m_per_s
        stiffness = laws.energy_limited_stiffness_N_per_m(
            self.limits.stiffness_N_per_m,
            self.limits.energy_limit_J,
            mass,
            error,
            velocity,
        )
        damping = laws.power_limited_damping_N_s_per_m(
            mass,
            stiffness,
            self.limits.power_limit_W,
            error,
            velocity,
            self._max_damping(inputs),
        )
        return self._finish(state, inputs, stiffness, damping, error)


class MseaController(_ControllerBase):
    """The multi-stage energy-aware controller of Section IV (see module doc).

    ``step`` handles what every tick shares (faults, the tank's charge, stage
    switches) and hands over to one method per stage:
    :meth:`free_motion_step` (Stage I), :meth:`collision_expected_step`
    (Stage II) and :meth:`at_contact_step` (Stage III).
    """

    has_stages = True
    has_tank = True

    def __init__(self, robot: RobotLimits, params: MseaParams = MseaParams(), keep_out: tuple = ()):
        """Builds the controller.

        Args:
            robot: the robot's limits.
            params: the MSEA parameters.
            keep_out: per obstacle (in ``ControllerInput.obstacle_index``
                order), whether it stands for a keep-out body region
                (``MseaParams.keep_out_regions``); toward those the tick uses
                ``keep_out_energy_J`` in place of E_SAFE. Empty: none.
        """
        super().__init__(robot)
        self._keep_out = tuple(bool(flag) for flag in keep_out)
        self.params = params

    # The values every tick reads are copied into plain attributes when the
    # parameters are set (validated once, by the frozen dataclasses), instead
    # of two attribute look-ups and a property call per use and tick.
    @property
    def params(self) -> MseaParams:
        """The MSEA parameters of this tick (assigning new ones refreshes the tick's copies).

        Toward a keep-out obstacle (``keep_out``) they are the assigned ones
        with ``safe_energy_J = keep_out_energy_J``.
        """
        return self._params

    @params.setter
    def params(self, params: MseaParams) -> None:
        if not isinstance(params, MseaParams):
            raise ValueError(f"params = {params!r} is not allowed: it must be an MseaParams")
        self._params = params
        self._base_params = params
        self._keep_out_params = dataclasses.replace(params, safe_energy_J=params.keep_out_energy_J)
        self._free_motion_stiffness = params.free_motion_stiffness_N_per_m
        self._max_energy_J = params.max_energy_J
        self._proximity_range_m = params.proximity_energy_range_m
        self._blend_s = params.stiffness_blend_time_s
        self._tank_capacity_J = params.tank_capacity_J
        limit = params.contact_speed_limit_m_per_s
        self._contact_speed_limit_m_per_s = math.inf if limit is None else limit

    @property
    def robot(self) -> RobotLimits:
        """The robot's limits (assigning new ones refreshes the tick's copies)."""
        return self._robot

    @robot.setter
    def robot(self, robot: RobotLimits) -> None:
        self._robot = robot
        self._control_period_s = robot.control_period_s

    def initial_state(self) -> ControllerState:
        """Stage I, nominal stiffness, full tank (H(0) = s(0)^2 / 2)."""
        params = self.params
        return ControllerState(
            stage=int(Stage.FREE_MOTION),
            stiffness_at_switch_N_per_m=params.free_motion_stiffness_N_per_m,
            stiffness_N_per_m=params.free_motion_stiffness_N_per_m,
            tank_energy_J=params.initial_tank_energy_J,
        )

    def handover_stiffness_N_per_m(
        self, mass_kg: float, error_m: float, velocity_m_per_s: float
    ) -> float:
        """The stiffness Stage III would apply now, eq. (20).

        Args:
            mass_kg: m_u (kg).
            error_m: x_V - x_R along u (m).
            velocity_m_per_s: velocity along u (m/s).
        """
        params = self.params
        return laws.energy_limited_stiffness_N_per_m(
            params.contact_stiffness_N_per_m,
            params.safe_energy_J,
            mass_kg,
            error_m,
            velocity_m_per_s,
        )

    def _blend_cap(self, state: ControllerState, time_s: float, nominal: float) -> float:
        """Upper bound on k after a switch: linear rise from the switch value."""
        blend_s = self._blend_s
        start = state.stiffness_at_switch_N_per_m
        if nominal <= start:
            return nominal
        elapsed = time_s - state.stage_entry_time_s
        if blend_s <= 0.0 or elapsed >= blend_s:
            return nominal
        return start + (nominal - start) * (elapsed / blend_s)

    def _damping_floor(self, state: ControllerState, time_s: float) -> float:
        """Lower bound on b after a switch: linear decay from the switch value."""
        blend_s = self._blend_s
        elapsed = time_s - state.stage_entry_time_s
        if blend_s <= 0.0 or elapsed >= blend_s:
            return 0.0
        return state.damping_at_switch_N_s_per_m * (1.0 - elapsed / blend_s)

    def _enter_stage(
        self, state: ControllerState, inputs: ControllerInput, stage: int, error: float
    ) -> ControllerState:
        changes = dict(
            stage=float(stage),
            stage_entry_time_s=inputs.time_s,
            stiffness_at_switch_N_per_m=state.stiffness_N_per_m,
            damping_at_switch_N_s_per_m=state.damping_N_s_per_m,
            plan_active=0.0,
        )
        if stage == _COLLISION_EXPECTED:
            changes.update(self._plan_stage2(state, inputs, error))
        return state._replace(**changes)

    def _plan_stage2(self, state: ControllerState, inputs: ControllerInput, error: float):
        """Eqs. (14)-(16) at Stage II entry: the braking plan and ramp length."""
        params = self.params
        mass = inputs.effective_mass_kg
        velocity = inputs.velocity_m_per_s
        energy = laws.total_energy_J(mass, state.stiffness_N_per_m, error, velocity)
        plan = plan_braking(
            velocity,
            state.force_N,
            energy - params.safe_energy_J,
            inputs.available_distance_m,
            mass,
            inputs.max_force_N / mass,  # eq. (8) along u
            self.robot.max_jerk_m_per_s3,
            params.braking_plan_mode,
        )
        if plan is None:
            return dict(plan_active=0.0, ramp_duration_s=params.min_braking_time_s)
        return dict(
            plan_active=1.0,
            plan_initial_deceleration_m_per_s2=plan.initial_deceleration_m_per_s2,
            plan_deceleration_m_per_s2=plan.plateau_deceleration_m_per_s2,
            plan_ramp_up_s=plan.ramp_up_s,
            plan_plateau_s=plan.plateau_s,
            plan_ramp_down_s=plan.ramp_down_s,
            ramp_duration_s=max(plan.duration_s, params.min_braking_time_s),
        )

    @staticmethod
    def plan_of(state: ControllerState, jerk_m_per_s3: float) -> BrakingPlan | None:
        """The Stage II plan stored in a state, or None."""
        if state.plan_active < 0.5:
            return None
        return BrakingPlan(
            state.plan_initial_deceleration_m_per_s2,
            state.plan_deceleration_m_per_s2,
            state.plan_ramp_up_s,
            state.plan_plateau_s,
            state.plan_ramp_down_s,
            jerk_m_per_s3,
        )

    def step(self, state: ControllerState, inputs: ControllerInput):
        """One control tick; returns (new state, output)."""
        if not trusted_inputs(inputs):
            return self._safe_output(state)
        if self._keep_out:
            # A keep-out part (module doc of MseaParams.keep_out_regions):
            # E_SAFE -> keep_out_energy_J for this tick's every law.
            index = inputs.obstacle_index
            keep_out = 0 <= index < len(self._keep_out) and self._keep_out[index]
            self._params = self._keep_out_params if keep_out else self._base_params
        position_m = inputs.position_m
        if state.initialized < 0.5:
            state = state._replace(position_m=position_m, stage_entry_time_s=inputs.time_s)
        # _ControllerBase._error, inlined (this runs every tick).
        reference_m = inputs.reference_position_m
        error = reference_m - position_m if math.isfinite(reference_m) else 0.0

        # Eq. (22): charge the tank with the exact work of the held force over
        # the last period, while in Stage III.
        if state.stage == _AT_CONTACT and state.initialized > 0.5:
            state = state._replace(
                tank_energy_J=tank.charge_tank_J(
                    state.tank_energy_J,
                    state.force_N,
                    position_m - state.position_m,
                    self._tank_capacity_J,
                )
            )

        # An unknown stage command (not exactly 1, 2 or 3, e.g. NaN) takes the
        # most conservative stage.
        command = inputs.stage
        stage = int(command) if command in (1, 2, 3) else _AT_CONTACT
        if stage != state.stage:
            state = self._enter_stage(state, inputs, stage, error)
        if stage == _FREE_MOTION:
            return self.free_motion_step(state, inputs, error)
        if stage == _COLLISION_EXPECTED:
            return self.collision_expected_step(state, inputs, error)
        return self.at_contact_step(state, inputs, error)

    def free_motion_energy_limit_J(self, separation_m: float, error_m: float) -> float:
        """The Stage I energy limit of eq. (12) at a perceived distance dbar.

        E_max as printed when ``proximity_energy_range_m`` is 0, or when the
        spring pulls the robot away from the obstacle (x_V - x < 0 along u:
        its energy then brakes an approach). Otherwise Remark 5's
        exteroception-adjusted E_I = E_SAFE + (E_max - E_SAFE)
        min(1, dbar / range) (an extension; docs/interpretation.md). A NaN or
        negative dbar reads as touching (E_SAFE), an infinite one as free.

        Args:
            separation_m: dbar = min(d_S, d_P) (m) of the critical obstacle.
            error_m: x_V - x along u (m), positive toward the obstacle.

        Returns:
            The energy limit (J), in [E_SAFE, E_max].
        """
        range_m = self._proximity_range_m
        if range_m <= 0.0 or error_m < 0.0:
            return self._max_energy_J
        params = self.params
        fraction = min(separation_m / range_m, 1.0) if separation_m > 0.0 else 0.0
        return params.safe_energy_J + (params.max_energy_J - params.safe_energy_J) * fraction

    def free_motion_step(self, state: ControllerState, inputs: ControllerInput, error_m: float):
        """Stage I: eqs. (12)-(13), after the switch blend."""
        mass = inputs.effective_mass_kg
        nominal = self._free_motion_stiffness
        if self._proximity_range_m <= 0.0 or error_m < 0.0:
            energy_limit_J = self._max_energy_J  # free_motion_energy_limit_J's first case
        else:
            energy_limit_J = self.free_motion_energy_limit_J(inputs.separation_distance_m, error_m)
        stiffness = laws.energy_limited_stiffness_N_per_m(
            nominal, energy_limit_J, mass, error_m, inputs.velocity_m_per_s
        )  # eq. (12)
        # _blend_cap and _damping_floor, inlined (this runs every tick): the
        # blend only acts within stiffness_blend_time_s of the switch.
        blend_s = self._blend_s
        elapsed = inputs.time_s - state.stage_entry_time_s
        if blend_s <= 0.0 or elapsed >= blend_s:
            stiffness = min(stiffness, nominal)
            floor = 0.0
        else:
            start = state.stiffness_at_switch_N_per_m
            if nominal > start:
                stiffness = min(stiffness, start + (nominal - start) * (elapsed / blend_s))
            else:
                stiffness = min(stiffness, nominal)
            floor = state.damping_at_switch_N_s_per_m * (1.0 - elapsed / blend_s)
        damping = laws.critical_damping_N_s_per_m(mass, stiffness)  # eq. (13)
        # _max_damping: max_stable_damping_N_s_per_m(m_u, T_R).
        damping = min(max(damping, floor), mass / self._control_period_s)
        return self._finish(state, inputs, stiffness, damping, error_m)

    def collision_expected_step(
        self, state: ControllerState, inputs: ControllerInput, error_m: float
    ):
        """Stage II: the eq. (17) stiffness ramp and the eq. (18) damping."""
        params = self.params
        mass = inputs.effective_mass_kg
        velocity = inputs.velocity_m_per_s
        elapsed = inputs.time_s - state.stage_entry_time_s
        plan = self.plan_of(state, self.robot.max_jerk_m_per_s3)
        ramp_target = params.stiffness_ramp_target
        if ramp_target == "handover" or (ramp_target == "handover_closing" and velocity > 0.0):
            # Ramp to the stiffness Stage III would apply at contact (eq. 20
            # now), so the force has no step at hand-over.
            target = self.handover_stiffness_N_per_m(mass, error_m, velocity)
        else:
            # Eq. (17) as written, towards k_0: the literal option, or, with
            # "handover_closing", the robot moving away (the return after a
            # contact with an obstacle that retreats, as in Section V). Should
            # it close in again, the target falls back to eq. (20) at once.
            # Not the default: where the obstacle keeps coming after the
            # robot retreats (the arm's human), the robot meets it stiffer
            # than eq. (20) allows (Stage III energy 1.12 E_SAFE measured).
            target = params.contact_stiffness_N_per_m
        start = state.stiffness_at_switch_N_per_m
        fraction = min(elapsed / state.ramp_duration_s, 1.0) if state.ramp_duration_s > 0 else 1.0
        stiffness = max(start + (target - start) * fraction, 0.0)  # eq. (17)
        critical = laws.critical_damping_N_s_per_m(mass, stiffness)
        if plan is None:
            damping = critical
        elif elapsed < plan.duration_s:
            # Eq. (18) with Remark 7 realises F_Cp(tau).
            damping = laws.tracking_damping_N_s_per_m(
                stiffness,
                error_m,
                velocity,
                plan.force_N(elapsed, mass),
                params.damping_saturation_N_s_per_m,
            )
        elif velocity > 0.0:
            # The profile has ended but the robot is still closing in: eq.
            # (18) with the final F_Cp(T) = 0 keeps the net control force
            # from accelerating the approach again (see the module doc).
            damping = max(
                critical,
                laws.tracking_damping_N_s_per_m(
                    stiffness, error_m, velocity, 0.0, params.damping_saturation_N_s_per_m
                ),
            )
        else:
            damping = critical
        if plan is None or elapsed >= plan.duration_s:
            # The profile is over (or none was made) and the robot may still
            # close in too fast: keep braking to E_SAFE within D (an
            # extension, ``laws.residual_braking_damping_N_s_per_m``).
            damping = max(damping, self._residual_braking_damping(inputs))
        damping = min(damping, self._max_damping(inputs))
        return self._finish(state, inputs, stiffness, damping, error_m)

    def _residual_braking_damping(self, inputs: ControllerInput) -> float:
        """``laws.residual_braking_damping_N_s_per_m`` on this tick, toward
        min(sqrt(2 E_SAFE / m_u), v_c) (N s/m)."""
        return laws.residual_braking_damping_N_s_per_m(
            inputs.effective_mass_kg,
            inputs.velocity_m_per_s,
            self.params.safe_energy_J,
            inputs.available_distance_m,
            inputs.max_force_N,
            self._contact_speed_limit_m_per_s,
        )

    def at_contact_step(self, state: ControllerState, inputs: ControllerInput, error_m: float):
        """Stage III: eqs. (19)-(21), then the tank, eqs. (23)-(24).

        With ``push_response = "yield"`` the law yields to a person who
        pushes (``msea_drake.core.push``): the spring acts on e' = x_V -
        delta - x with delta from :meth:`yield_offset_m`, the force toward
        the person is at most sqrt(2 k_0 E_SAFE), and motion away from them
        is damped at 2 sqrt(m_u k_0) without eq. (21)'s power cap.
        """
        params = self.params
        mass = inputs.effective_mass_kg
        velocity = inputs.velocity_m_per_s
        nominal = params.contact_stiffness_N_per_m
        yielding = params.push_response == "yield"
        offset_m = 0.0
        if yielding:
            offset_m = self.yield_offset_m(state, inputs, error_m)
            state = state._replace(
                **{
                    YIELD_OFFSET_FIELD: offset_m,
                    YIELD_TIME_FIELD: -1.0 - inputs.time_s,
                    YIELD_POSITION_FIELD: inputs.position_m,
                }
            )
        spring_error_m = error_m - offset_m
        stiffness = self.handover_stiffness_N_per_m(mass, spring_error_m, velocity)  # eq. (20)
        stiffness = min(stiffness, self._blend_cap(state, inputs.time_s, nominal))
        if yielding and velocity <= 0.0:
            # Moving away from the person: no power cap (routing), and the
            # damping of k_0, so the push's kinetic energy is shed even where
            # eq. (20) has switched the spring off.
            damping = laws.critical_damping_N_s_per_m(mass, nominal)
        else:
            damping = laws.power_limited_damping_N_s_per_m(
                mass,
                stiffness,
                params.safe_power_W,
                spring_error_m,
                velocity,
                self._max_damping(inputs),
            )  # eq. (21)
        if velocity > self._contact_speed_limit_m_per_s:
            # Closing in faster than v_c (MseaParams.contact_speed_limit_m_per_s):
            # brake the excess, as Stage II does, whatever eq. (21) allows.
            damping = max(damping, self._residual_braking_damping(inputs))
        damping = min(
            max(damping, self._damping_floor(state, inputs.time_s)), self._max_damping(inputs)
        )
        desired = _clip_force(
            laws.impedance_force_N(stiffness, damping, spring_error_m, velocity),
            inputs.max_force_N,
        )
        if yielding:
            # Never press on the person harder than eq. (20)'s spring can.
            desired = min(desired, push.yield_force_limit_N(nominal, params.safe_energy_J))
        command = tank.gate_force(
            desired,
            velocity,
            state.tank_energy_J,
            params.min_tank_energy_J,
            self.robot.control_period_s,
            inputs.max_force_N / mass,
        )
        # The stiffness a following stage starts from (its spring acts on the
        # true error x_V - x): with the yield law no more than eq. (20)
        # allows on it, or leaving Stage III would release the push at once.
        handed_over = (
            min(stiffness, self.handover_stiffness_N_per_m(mass, error_m, velocity))
            if offset_m > 0.0
            else stiffness
        )
        new_state = _after_tick(state, command.force_N, handed_over, damping, inputs.position_m)
        return new_state, ControlOutput(
            command.force_N,
            stiffness,
            damping,
            laws.total_energy_J(mass, stiffness, spring_error_m, velocity),
            command.predicted_power_W,
            new_state.tank_energy_J,
        )

    def yield_offset_m(
        self, state: ControllerState, inputs: ControllerInput, error_m: float
    ) -> float:
        """The yield law's anchor offset delta this tick (``core.push.ratchet_offset_m``).

        A new Stage III stay starts from delta = 0 (its first tick is the one
        whose time is the stage's entry time, which ``step`` has just set),
        unless it begins within ``push_memory_s`` of the last Stage III tick
        with no Stage II plan in between: a contact that flickers (the
        person's force dips below F_delta / 2 for a few ticks) goes on
        yielding instead of springing the push back at the person, and the
        retreat over the gap is taken up too. Otherwise the displacement is
        the one since the last tick (0 on a tick whose axis changed: the
        adapter then resets the last position, as for the tank). A
        displacement across an axis change is no displacement, but either
        sign errs on the safe side: delta never exceeds max(x_V - x, 0).

        Args:
            state: the state before this tick (its stage entry already set).
            inputs: this tick's measurements.
            error_m: x_V - x along u (m).

        Returns:
            delta (m), in [0, max(error_m, 0)].
        """
        previous = getattr(state, YIELD_OFFSET_FIELD)
        displacement = inputs.position_m - state.position_m if state.initialized > 0.5 else 0.0
        if inputs.time_s == state.stage_entry_time_s:
            marker = getattr(state, YIELD_TIME_FIELD)
            last_s = -1.0 - marker
            if marker < 0.0 and inputs.time_s - last_s <= self.params.push_memory_s:
                displacement = inputs.position_m - getattr(state, YIELD_POSITION_FIELD)
            else:
                previous = 0.0
        return push.ratchet_offset_m(previous, error_m, displacement)
