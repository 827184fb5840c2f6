"""The three controllers compared in Section V, as pure per-tick step functions.

``ImpedanceController`` (IC, eq. 4), ``SeaController`` (energy- and
power-limited impedance control of [14]) and ``MseaController`` (the paper's
multi-stage energy-aware controller, Section IV) share one state layout,
:class:`ControllerState`, and one step signature, so the Drake adapter
(``msea_drake.systems.controller``) and a real control loop can swap them.

A step takes the state after the previous tick and the measurements of this
tick and returns the new state and the force to hold over the next control
period (zero-order hold).

MSEA details fixed by ``docs/interpretation.md``:

- Stage I: eqs. (12)-(13). Stage II: eqs. (14)-(18) with Remark 7, planned
  once at entry by :func:`msea_drake.core.braking_plan.plan_braking`.
  Stage III: eqs. (19)-(21) and the energy tank, eqs. (22)-(24), which
  integrates only in Stage III and keeps its level in between.
- The stage is an input (decided by the FSM, Remark 8). The controller notices
  a switch by comparing it with the stage it applied last tick.
- After any switch the stiffness may rise towards the new stage's nominal
  value only linearly over ``stiffness_blend_time_s``; decreases apply at once.
- Non-finite measurements take the safe side: a non-finite position,
  velocity or time gives zero force; a non-finite reference gives pure
  damping; an unknown stage command is applied as Stage III.
"""

import math
from typing import NamedTuple

from msea_drake.core import laws, tank
from msea_drake.core.braking_plan import BrakingPlan, plan_braking
from msea_drake.core.fsm import Stage
from msea_drake.core.params import ImpedanceGains, MseaParams, RobotLimits, SeaLimits

#: Stage value reported by controllers that have no stages (IC, SEA).
NO_STAGE = 0


class ControllerState(NamedTuple):
    """Everything a controller carries from one tick to the next.

    Attributes:
        stage: the stage applied last tick (0 for IC / SEA).
        stage_entry_time_s: when the current stage began.
        stiffness_at_switch_N_per_m: applied k just before that switch.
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
    """

    stage: float = NO_STAGE
    stage_entry_time_s: float = 0.0
    stiffness_at_switch_N_per_m: float = 0.0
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
    """Measurements of one tick.

    Attributes:
        time_s: t_k.
        position_m: x_R.
        velocity_m_per_s: xdot_R.
        reference_position_m: x_V.
        stage: the FSM's stage (ignored by IC / SEA).
        available_distance_m: D = dbar - d_O, the room for Stage II braking.
    """

    time_s: float
    position_m: float
    velocity_m_per_s: float
    reference_position_m: float
    stage: int = NO_STAGE
    available_distance_m: float = math.inf


def _clip_force(force_N: float, max_force_N: float) -> float:
    return min(max(force_N, -max_force_N), max_force_N)


def _unsafe_inputs(inputs: ControllerInput) -> bool:
    return not (
        math.isfinite(inputs.position_m)
        and math.isfinite(inputs.velocity_m_per_s)
        and math.isfinite(inputs.time_s)
    )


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
            laws.impedance_force_N(stiffness, damping, error_m, velocity),
            self.robot.max_force_N,
        )
        new_state = state._replace(
            force_N=force,
            stiffness_N_per_m=stiffness,
            damping_N_s_per_m=damping,
            position_m=inputs.position_m,
            initialized=1.0,
            **changes,
        )
        output = ControlOutput(
            force,
            stiffness,
            damping,
            laws.total_energy_J(self.robot.mass_kg, stiffness, error_m, velocity),
            force * velocity,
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
        if _unsafe_inputs(inputs):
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
        if _unsafe_inputs(inputs):
            return self._safe_output(state)
        mass = self.robot.mass_kg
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
            self.robot.max_stable_damping_N_s_per_m,
        )
        return self._finish(state, inputs, stiffness, damping, error)


class MseaController(_ControllerBase):
    """The multi-stage energy-aware controller of Section IV (see module doc)."""

    has_stages = True
    has_tank = True

    def __init__(self, robot: RobotLimits, params: MseaParams = MseaParams()):
        super().__init__(robot)
        if not isinstance(params, MseaParams):
            raise ValueError(f"params = {params!r} is not allowed: it must be an MseaParams")
        self.params = params

    def initial_state(self) -> ControllerState:
        """Stage I, nominal stiffness, full tank (H(0) = s(0)^2 / 2)."""
        params = self.params
        return ControllerState(
            stage=int(Stage.FREE_MOTION),
            stiffness_at_switch_N_per_m=params.free_motion_stiffness_N_per_m,
            stiffness_N_per_m=params.free_motion_stiffness_N_per_m,
            tank_energy_J=params.initial_tank_energy_J,
        )

    def handover_stiffness_N_per_m(self, error_m: float, velocity_m_per_s: float) -> float:
        """The stiffness Stage III would apply now, eq. (20)."""
        params = self.params
        return laws.energy_limited_stiffness_N_per_m(
            params.contact_stiffness_N_per_m,
            params.safe_energy_J,
            self.robot.mass_kg,
            error_m,
            velocity_m_per_s,
        )

    def _blend_cap(self, state: ControllerState, time_s: float, nominal: float) -> float:
        """Upper bound on k after a switch: linear rise from the switch value."""
        blend_s = self.params.stiffness_blend_time_s
        start = state.stiffness_at_switch_N_per_m
        if nominal <= start:
            return nominal
        elapsed = time_s - state.stage_entry_time_s
        if blend_s <= 0.0 or elapsed >= blend_s:
            return nominal
        return start + (nominal - start) * (elapsed / blend_s)

    def _enter_stage(
        self, state: ControllerState, inputs: ControllerInput, stage: int, error: float
    ) -> ControllerState:
        changes = dict(
            stage=float(stage),
            stage_entry_time_s=inputs.time_s,
            stiffness_at_switch_N_per_m=state.stiffness_N_per_m,
            plan_active=0.0,
        )
        if stage == Stage.COLLISION_EXPECTED:
            changes.update(self._plan_stage2(state, inputs, error))
        return state._replace(**changes)

    def _plan_stage2(self, state: ControllerState, inputs: ControllerInput, error: float):
        """Eqs. (14)-(16) at Stage II entry: the braking plan and ramp length."""
        params = self.params
        robot = self.robot
        velocity = inputs.velocity_m_per_s
        energy = laws.total_energy_J(robot.mass_kg, state.stiffness_N_per_m, error, velocity)
        plan = plan_braking(
            velocity,
            state.force_N,
            energy - params.safe_energy_J,
            inputs.available_distance_m,
            robot.mass_kg,
            robot.max_acceleration_m_per_s2,
            robot.max_jerk_m_per_s3,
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
        params = self.params
        robot = self.robot
        mass = robot.mass_kg
        if _unsafe_inputs(inputs):
            return self._safe_output(state)
        if state.initialized < 0.5:
            state = state._replace(position_m=inputs.position_m, stage_entry_time_s=inputs.time_s)
        error = self._error(inputs)
        velocity = inputs.velocity_m_per_s
        time_s = inputs.time_s

        # Eq. (22): charge the tank with the exact work of the held force over
        # the last period, while in Stage III.
        if state.stage == Stage.AT_CONTACT and state.initialized > 0.5:
            state = state._replace(
                tank_energy_J=tank.charge_tank_J(
                    state.tank_energy_J,
                    state.force_N,
                    inputs.position_m - state.position_m,
                    params.tank_capacity_J,
                )
            )

        # An unknown stage command (not exactly 1, 2 or 3, e.g. NaN) takes the
        # most conservative stage.
        stage = int(inputs.stage) if inputs.stage in (1, 2, 3) else int(Stage.AT_CONTACT)
        if stage != state.stage:
            state = self._enter_stage(state, inputs, stage, error)

        if stage == Stage.FREE_MOTION:
            nominal = params.free_motion_stiffness_N_per_m
            stiffness = laws.energy_limited_stiffness_N_per_m(
                nominal, params.max_energy_J, mass, error, velocity
            )  # eq. (12)
            stiffness = min(stiffness, self._blend_cap(state, time_s, nominal))
            damping = laws.critical_damping_N_s_per_m(mass, stiffness)  # eq. (13)
            return self._finish(state, inputs, stiffness, damping, error)

        if stage == Stage.COLLISION_EXPECTED:
            elapsed = time_s - state.stage_entry_time_s
            if params.stiffness_ramp_target == "handover":
                target = self.handover_stiffness_N_per_m(error, velocity)
            else:
                target = params.contact_stiffness_N_per_m
            start = state.stiffness_at_switch_N_per_m
            fraction = (
                min(elapsed / state.ramp_duration_s, 1.0) if state.ramp_duration_s > 0 else 1.0
            )
            stiffness = start + (target - start) * fraction  # eq. (17)
            stiffness = max(stiffness, 0.0)
            plan = self.plan_of(state, robot.max_jerk_m_per_s3)
            critical = laws.critical_damping_N_s_per_m(mass, stiffness)
            if plan is None:
                damping = critical
            else:
                # Eq. (18) with Remark 7 realises F_Cp(tau); once the profile
                # has ended (F_Cp = 0) the damping blends into critical damping
                # over the blend time, so the force has no step there.
                after_s = elapsed - plan.duration_s
                blend_s = params.stiffness_blend_time_s
                weight = 1.0 if blend_s <= 0.0 else min(max(after_s / blend_s, 0.0), 1.0)
                if weight >= 1.0:
                    damping = critical
                else:
                    tracking = laws.tracking_damping_N_s_per_m(
                        stiffness,
                        error,
                        velocity,
                        plan.force_N(elapsed, mass),
                        params.damping_saturation_N_s_per_m,
                    )
                    damping = (1.0 - weight) * tracking + weight * critical
            damping = min(damping, robot.max_stable_damping_N_s_per_m)
            return self._finish(state, inputs, stiffness, damping, error)

        # Stage III, eqs. (19)-(21), then the tank, eqs. (23)-(24).
        nominal = params.contact_stiffness_N_per_m
        stiffness = self.handover_stiffness_N_per_m(error, velocity)  # eq. (20)
        stiffness = min(stiffness, self._blend_cap(state, time_s, nominal))
        damping = laws.power_limited_damping_N_s_per_m(
            mass,
            stiffness,
            params.safe_power_W,
            error,
            velocity,
            robot.max_stable_damping_N_s_per_m,
        )  # eq. (21)
        desired = _clip_force(
            laws.impedance_force_N(stiffness, damping, error, velocity),
            robot.max_force_N,
        )
        command = tank.gate_force(
            desired,
            velocity,
            state.tank_energy_J,
            params.min_tank_energy_J,
            robot.control_period_s,
            robot.max_acceleration_m_per_s2,
        )
        new_state = state._replace(
            force_N=command.force_N,
            stiffness_N_per_m=stiffness,
            damping_N_s_per_m=damping,
            position_m=inputs.position_m,
            initialized=1.0,
        )
        return new_state, ControlOutput(
            command.force_N,
            stiffness,
            damping,
            laws.total_energy_J(mass, stiffness, error, velocity),
            command.predicted_power_W,
            new_state.tank_energy_J,
        )
