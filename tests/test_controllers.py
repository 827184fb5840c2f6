"""Tests of the IC, SEA and MSEA step functions (msea_drake.core.controllers).

No Drake: every controller drives a 1-DOF point mass m_R = 1 kg integrated
with semi-implicit Euler at T_R = 1 ms (v += (F_C + F_I) / m T_R, then
x += v T_R), with the Section V reference x_V = 2 sin t and, where a contact
is needed, the Section V obstacle x_O = 2.5 - sin t as a one-sided spring
F_I = -k_m (x_R - x_O), k_m = 100 N/m (eq. 2).
"""

import dataclasses
import itertools
import math
from typing import NamedTuple

import pytest

from msea_drake.core import laws
from msea_drake.core.braking_plan import plan_braking
from msea_drake.core.controllers import (
    CONTROLLER_STATE_SIZE,
    ControllerInput,
    ControllerState,
    ImpedanceController,
    MseaController,
    SeaController,
    slider_input,
)
from msea_drake.core.params import ImpedanceGains, MseaParams, RobotLimits, SeaLimits

ROBOT = RobotLimits()
MASS = ROBOT.mass_kg
PERIOD = ROBOT.control_period_s
CONTACT_STIFFNESS = 100.0  # k_m, Section V
# Energy caps: E_tot(k) = K + (E - K)(1 + delta), a few ulp of E <= 10 J.
ENERGY_TOL_J = 1e-9
# Largest force change per tick the jerk limit j_m of Fig. 4 allows the
# robot: m_R j_m T_R = 1 kg * 1000 m/s^3 * 1 ms = 1 N (1 % of F_m). A switch
# that moves F_C by more than this in one tick is a step no jerk-limited
# actuator would produce; used as the "no big step" bound at stage switches.
MAX_FORCE_STEP_N = MASS * ROBOT.max_jerk_m_per_s3 * PERIOD


def reference(time_s):
    return 2.0 * math.sin(time_s)


def obstacle(time_s):
    return 2.5 - math.sin(time_s)


class Tick(NamedTuple):
    inputs: ControllerInput
    output: object  # ControlOutput
    state: object  # ControllerState after the step
    interaction_force_N: float
    next_position_m: float
    next_velocity_m_per_s: float


def simulate(
    controller,
    duration_s,
    stage=lambda t: 0,
    distance=lambda t: math.inf,
    with_obstacle=False,
    corrupt=None,
):
    """Closed loop on the point mass; returns one Tick per control period.

    ``corrupt(k, inputs)`` may replace the measurements the controller sees
    (the plant keeps its true state).
    """
    state = controller.initial_state()
    position, velocity = 0.0, 0.0
    ticks = []
    for k in range(round(duration_s / PERIOD)):
        time_s = k * PERIOD
        inputs = slider_input(
            ROBOT, time_s, position, velocity, reference(time_s), stage(time_s), distance(time_s)
        )
        if corrupt is not None:
            inputs = corrupt(k, inputs)
        state, output = controller.step(state, inputs)
        interaction_N = 0.0
        if with_obstacle and position > obstacle(time_s):
            interaction_N = -CONTACT_STIFFNESS * (position - obstacle(time_s))  # eq. (2)
        velocity += (output.force_N + interaction_N) / MASS * PERIOD
        position += velocity * PERIOD
        ticks.append(Tick(inputs, output, state, interaction_N, position, velocity))
    return ticks


def kinetic_J(tick):
    return 0.5 * MASS * tick.inputs.velocity_m_per_s**2


def error_m(tick):
    return tick.inputs.reference_position_m - tick.inputs.position_m


def _all_finite(output):
    return all(math.isfinite(value) for value in output)


# ---------------------------------------------------------------- IC, SEA


def test_ic_is_eq4_exactly():
    gains = ImpedanceGains()
    ticks = simulate(ImpedanceController(ROBOT, gains), 4.0 * math.pi, with_obstacle=True)
    for tick in ticks:
        velocity = tick.inputs.velocity_m_per_s
        force = gains.stiffness_N_per_m * error_m(tick) - gains.damping_N_s_per_m * velocity
        expected = min(max(force, -ROBOT.max_force_N), ROBOT.max_force_N)
        # The same arithmetic as eq. (4): bitwise equal.
        assert tick.output.force_N == expected
        assert tick.output.stiffness_N_per_m == gains.stiffness_N_per_m
        assert tick.output.damping_N_s_per_m == gains.damping_N_s_per_m
        assert tick.output.power_W == expected * velocity
    assert any(tick.interaction_force_N != 0.0 for tick in ticks)  # contact happened
    # The run stays below F_m (max 24.5 N); the actuator limit separately:
    # eq. (4) asks 100 * 2 - 20 * (-1) = 220 N, clipped to F_m = 100 N.
    controller = ImpedanceController(ROBOT, gains)
    _, output = controller.step(
        controller.initial_state(), slider_input(ROBOT, 0.0, 0.0, -1.0, 2.0)
    )
    assert output.force_N == ROBOT.max_force_N
    _, output = controller.step(
        controller.initial_state(), slider_input(ROBOT, 0.0, 0.0, 1.0, -2.0)
    )
    assert output.force_N == -ROBOT.max_force_N


def test_sea_energy_and_power_limits():
    limits = SeaLimits()
    ticks = simulate(SeaController(ROBOT, limits), 4.0 * math.pi, with_obstacle=True)
    capped = 0
    for tick in ticks:
        velocity = tick.inputs.velocity_m_per_s
        energy_J = tick.output.total_energy_J
        assert energy_J == laws.total_energy_J(
            MASS, tick.output.stiffness_N_per_m, error_m(tick), velocity
        )
        assert 0.0 <= tick.output.stiffness_N_per_m <= limits.stiffness_N_per_m
        assert tick.output.damping_N_s_per_m >= 0.0
        if kinetic_J(tick) < limits.energy_limit_J:  # "where possible"
            assert energy_J <= limits.energy_limit_J + ENERGY_TOL_J
        capped += tick.output.stiffness_N_per_m < limits.stiffness_N_per_m
        # Eq. (21) form; the m / T_R damping clip never binds for these
        # limits (test_laws), clipping F to F_m only lowers |P_c|. Rounding:
        # ulp of |k e v| <= ~30 W.
        assert tick.output.power_W <= limits.power_limit_W + 1e-12
    # The reference asks for up to 200 J: the cap must have been active.
    assert capped > len(ticks) // 10


# ---------------------------------------------------------------- MSEA stages


@pytest.mark.parametrize("amplitude", [1.0, 3.0])
def test_msea_stage_one_energy_cap(amplitude):
    # x_V = A sin 3t. A = 3 (max |xdot_V| = 9 m/s, 40.5 J) violates Remark 5
    # on purpose: the reference asks for more than E_max all the time.
    params = MseaParams()
    controller = MseaController(ROBOT, params)
    state = controller.initial_state()
    position, velocity = 0.0, 0.0
    capped = 0
    for k in range(int(4.0 * math.pi / PERIOD)):
        time_s = k * PERIOD
        inputs = slider_input(
            ROBOT, time_s, position, velocity, amplitude * math.sin(3.0 * time_s), 1
        )
        state, output = controller.step(state, inputs)
        kinetic = 0.5 * MASS * velocity * velocity
        assert 0.0 <= output.stiffness_N_per_m <= params.free_motion_stiffness_N_per_m
        # Eq. (13): critical damping of the applied k.
        assert output.damping_N_s_per_m == laws.critical_damping_N_s_per_m(
            MASS, output.stiffness_N_per_m
        )
        if kinetic < params.max_energy_J:
            assert output.total_energy_J <= params.max_energy_J + ENERGY_TOL_J
        capped += output.stiffness_N_per_m < params.free_motion_stiffness_N_per_m
        velocity += output.force_N / MASS * PERIOD
        position += velocity * PERIOD
    # Not vacuous: eq. (12) capped k on most ticks (measured: 71 % for A = 1,
    # 96 % for A = 3).
    assert capped > 0.5 * k


def _stage_three_run(initial_tank_state):
    params = MseaParams(initial_tank_state=initial_tank_state)
    controller = MseaController(ROBOT, params)
    ticks = simulate(controller, 4.0 * math.pi, stage=lambda t: 3, with_obstacle=True)
    return params, ticks


@pytest.mark.parametrize("initial_tank_state", [5.0, 0.6])
def test_msea_stage_three_energy_power_and_tank(initial_tank_state):
    # s(0) = 5 (Section V, H(0) = 12.5 J) and s(0) = 0.6 (H(0) = 0.18 J, so
    # that the tank empties and the eq. (23) gating is exercised).
    params, ticks = _stage_three_run(initial_tank_state)
    eps = params.min_tank_energy_J
    gated_ticks = 0
    previous = None
    for tick in ticks:
        output = tick.output
        if kinetic_J(tick) < params.safe_energy_J:
            assert output.total_energy_J <= params.safe_energy_J + ENERGY_TOL_J
        assert output.damping_N_s_per_m >= laws.critical_damping_N_s_per_m(
            MASS, output.stiffness_N_per_m
        )
        # Eq. (21); the clip m / T_R never binds (k_0 E_SAFE / (2 P_SAFE) =
        # 100 N s/m, see test_laws); tank gating only lowers P_c.
        assert output.power_W <= params.safe_power_W + 1e-12
        # Eq. (22): the tank is charged with the exact work of the held force.
        if previous is not None:
            work_J = previous.output.force_N * (tick.inputs.position_m - previous.inputs.position_m)
            assert output.tank_energy_J == min(
                previous.output.tank_energy_J - work_J, params.tank_capacity_J
            )
            # Floor: the budgeted gating keeps the *predicted* draw F v T_R
            # within H - eps, but the robot moves (v + dv) T_R during the
            # period, so the real draw exceeds the prediction by
            # F (v_k+1 - v_k) T_R (second order: <= |F| (|F| + |F_I|) T_R^2 / m).
            # Each tick may lose at most that below min(eps, H_k-1).
            overshoot_J = max(
                previous.output.force_N
                * (tick.inputs.velocity_m_per_s - previous.inputs.velocity_m_per_s)
                * PERIOD,
                0.0,
            )
            floor_J = min(eps, previous.output.tank_energy_J) - overshoot_J
            assert output.tank_energy_J >= floor_J - 1e-15
        gated_ticks += output.tank_energy_J < eps + 1e-3
        previous = tick
    if initial_tank_state < 1.0:
        assert gated_ticks > 100  # the floor really was reached


def test_msea_tank_never_below_floor_exactly():
    params, ticks = _stage_three_run(0.6)
    assert min(tick.output.tank_energy_J for tick in ticks) >= params.min_tank_energy_J


# ---------------------------------------------------------------- stage sequence


def forced_sequence(time_s):
    """I for 0.6 s, II for 0.4 s, III for 1 s, then I (driven by hand)."""
    if time_s < 0.6:
        return 1
    if time_s < 1.0:
        return 2
    if time_s < 2.0:
        return 3
    return 1


def _switch_steps(ticks):
    """(stage before, stage after, |dF|) at every tick where the stage changed."""
    steps = []
    for before, after in itertools.pairwise(ticks):
        if after.state.stage != before.state.stage:
            steps.append(
                (
                    before.state.stage,
                    after.state.stage,
                    abs(after.output.force_N - before.output.force_N),
                )
            )
    return steps


@pytest.mark.parametrize(
    "available_distance_m",
    # 0.3 m: a braking plan that ends before the contact (plan T = 0.34 s);
    # inf: no plan (plan_braking needs a finite D), pure eq. (17) ramp.
    [0.3, math.inf],
)
def test_forced_stage_sequence_has_no_force_steps(available_distance_m):
    controller = MseaController(ROBOT)
    ticks = simulate(
        controller, 3.0, stage=forced_sequence, distance=lambda t: available_distance_m
    )
    steps = _switch_steps(ticks)
    assert [(int(a), int(b)) for a, b, _ in steps] == [(1, 2), (2, 3), (3, 1)]
    for _, _, step_N in steps:
        # See MAX_FORCE_STEP_N. Measured: D = 0.3 m: 0.92 N (I -> II, the
        # Remark 7 tanh deficit at b_raw = 40 N s/m, v = 1.75 m/s), 0.77 N
        # (II -> III, eq. 21 power cap), 0.01 N (III -> I); D = inf: <= 0.01 N.
        assert step_N <= MAX_FORCE_STEP_N
    assert all(_all_finite(tick.output) for tick in ticks)


def test_early_contact_force_step_only_brakes():
    """Contact before the eq. (17) ramp ends: the stiffness drops at once.

    By design ("decreases apply at once", the safe direction) the force may
    step at II -> III, but only away from the obstacle: it never pushes the
    robot harder into the contact than just before it.
    """
    ticks = simulate(MseaController(ROBOT), 3.0, stage=forced_sequence, distance=lambda t: 1.0)
    for before, after in itertools.pairwise(ticks):
        if before.state.stage == 2 and after.state.stage == 3:
            assert after.output.force_N <= before.output.force_N + MAX_FORCE_STEP_N
            break
    else:
        raise AssertionError("no II -> III switch in the forced sequence")


def test_stage_two_plan_end_has_no_force_step():
    ticks = simulate(MseaController(ROBOT), 3.0, stage=forced_sequence, distance=lambda t: 0.3)
    stage_two = [tick for tick in ticks if tick.state.stage == 2]
    steps = [abs(b.output.force_N - a.output.force_N) for a, b in itertools.pairwise(stage_two)]
    assert max(steps) <= MAX_FORCE_STEP_N


def test_stage_two_follows_the_planned_profile():
    params = MseaParams()
    controller = MseaController(ROBOT, params)
    available_m = 0.3
    ticks = simulate(controller, 1.0, stage=forced_sequence, distance=lambda t: available_m)
    entry = next(i for i, tick in enumerate(ticks) if tick.state.stage == 2)
    before, first = ticks[entry - 1], ticks[entry]
    # The plan of eqs. (14)-(16), recomputed from the entry data: F_Cp0 and
    # E_tot with the force and stiffness held just before entry.
    velocity0 = first.inputs.velocity_m_per_s
    energy_J = laws.total_energy_J(MASS, before.output.stiffness_N_per_m, error_m(first), velocity0)
    plan = plan_braking(
        velocity0,
        before.output.force_N,
        energy_J - params.safe_energy_J,
        available_m,
        MASS,
        ROBOT.max_acceleration_m_per_s2,
        ROBOT.max_jerk_m_per_s3,
    )
    assert MseaController.plan_of(first.state, ROBOT.max_jerk_m_per_s3) == plan
    entry_s = first.inputs.time_s
    ramp_s = max(plan.duration_s, params.min_braking_time_s)
    start_k = before.output.stiffness_N_per_m
    followed = 0
    in_plan = 0
    for tick in ticks[entry:]:
        if tick.state.stage != 2:
            break
        tau = tick.inputs.time_s - entry_s
        velocity = tick.inputs.velocity_m_per_s
        # Eq. (17): linear ramp to the stiffness Stage III would apply now.
        target_k = controller.handover_stiffness_N_per_m(MASS, error_m(tick), velocity)
        expected_k = start_k + (target_k - start_k) * min(tau / ramp_s, 1.0)
        assert tick.output.stiffness_N_per_m == pytest.approx(expected_k, rel=1e-12)
        if tau > plan.duration_s:
            continue
        in_plan += 1
        planned_N = plan.force_N(tau, MASS)
        spring_N = tick.output.stiffness_N_per_m * error_m(tick)
        raw = (spring_N - planned_N) / velocity  # eq. (18)
        ratio = raw / params.damping_saturation_N_s_per_m
        if 0.0 < ratio <= 0.5:
            # Unsaturated: F_C = F_Cp up to the tanh deficit of Remark 7,
            # |F - F_Cp| = |k e - F_Cp| (1 - tanh(r) / r) <= |k e - F_Cp| r^2 / 3.
            bound_N = abs(spring_N - planned_N) * ratio * ratio / 3.0
            assert abs(tick.output.force_N - planned_N) <= bound_N + 1e-9
            followed += 1
    # Not vacuous: most of the profile was tracked without saturation.
    assert in_plan > 300
    assert followed >= 0.9 * in_plan


# ---------------------------------------------------------------- faults

BAD_VALUES = [math.nan, math.inf, -math.inf]
CONTROLLERS = {
    "ic": lambda: ImpedanceController(ROBOT),
    "sea": lambda: SeaController(ROBOT),
    "msea": lambda: MseaController(ROBOT),
}


def _warm_state(controller, stage, ticks=300):
    """State after a short closed-loop run ending in ``stage`` (0.2 s in it)."""
    run = simulate(
        controller,
        ticks * PERIOD,
        stage=lambda t: 1 if t < 0.1 else stage,
        distance=lambda t: 0.5,
    )
    last = run[-1]
    return last.state, last.next_position_m, last.next_velocity_m_per_s, ticks * PERIOD


CASES = [(name, stage) for name in CONTROLLERS for stage in ((1, 2, 3) if name == "msea" else (0,))]


@pytest.mark.parametrize("bad", BAD_VALUES)
@pytest.mark.parametrize("field", ["position_m", "velocity_m_per_s"])
@pytest.mark.parametrize("name, stage", CASES)
def test_non_finite_robot_state_gives_zero_force(name, stage, field, bad):
    controller = CONTROLLERS[name]()
    state, position, velocity, time_s = _warm_state(controller, stage)
    inputs = slider_input(ROBOT, time_s, position, velocity, reference(time_s), stage, 0.5)
    new_state, output = controller.step(state, inputs._replace(**{field: bad}))
    assert output.force_N == 0.0
    assert _all_finite(output)
    assert all(math.isfinite(value) for value in new_state)
    # And the next good tick is finite again (the state was not poisoned).
    _, output = controller.step(new_state, inputs._replace(time_s=time_s + PERIOD))
    assert _all_finite(output)


@pytest.mark.parametrize("bad", BAD_VALUES)
@pytest.mark.parametrize("name, stage", CASES)
def test_non_finite_reference_gives_pure_damping(name, stage, bad):
    controller = CONTROLLERS[name]()
    state, position, velocity, time_s = _warm_state(controller, stage)
    inputs = slider_input(ROBOT, time_s, position, velocity, bad, stage, 0.5)
    _, output = controller.step(state, inputs)
    assert _all_finite(output)
    assert output.damping_N_s_per_m >= 0.0
    # F_C = -b xdot_R: dissipative only.
    expected = -output.damping_N_s_per_m * velocity
    assert output.force_N == min(max(expected, -ROBOT.max_force_N), ROBOT.max_force_N)
    assert output.power_W <= 0.0


@pytest.mark.parametrize("bad", [*BAD_VALUES, -1.0, 1e9])
@pytest.mark.parametrize("stage", [1, 2, 3])
def test_bad_available_distance_is_finite(stage, bad):
    # A bad D at Stage II entry (and during it) must not break the plan:
    # plan_braking returns None for a non-finite D (eq. 17 ramp with critical
    # damping), and clips a negative one to 0 (hardest plan).
    controller = MseaController(ROBOT)
    state, position, velocity, time_s = _warm_state(controller, 1)
    for k in range(100):
        inputs = slider_input(
            ROBOT, time_s + k * PERIOD, position, velocity, reference(time_s), stage, bad
        )
        state, output = controller.step(state, inputs)
        assert _all_finite(output)
        assert abs(output.force_N) <= ROBOT.max_force_N
        assert output.damping_N_s_per_m >= 0.0


@pytest.mark.parametrize("unknown", [0, 4, -1, 2.5e9])
def test_unknown_stage_is_treated_as_contact(unknown):
    controller = MseaController(ROBOT)
    state, position, velocity, time_s = _warm_state(controller, 1)
    inputs = slider_input(ROBOT, time_s, position, velocity, reference(time_s), unknown, 0.5)
    as_contact = controller.step(state, inputs._replace(stage=3))
    assert controller.step(state, inputs) == as_contact


@pytest.mark.parametrize("bad", BAD_VALUES)
def test_non_finite_stage_does_not_raise(bad):
    # Regression: int(nan) raised ValueError and int(inf) OverflowError in
    # MseaController.step. A Drake port carries the stage as a double.
    controller = MseaController(ROBOT)
    state, position, velocity, time_s = _warm_state(controller, 1)
    inputs = slider_input(ROBOT, time_s, position, velocity, reference(time_s), bad, 0.5)
    new_state, output = controller.step(state, inputs)
    assert _all_finite(output)
    # The safe side is the most conservative stage, as for unknown stages.
    assert (new_state, output) == controller.step(state, inputs._replace(stage=3))


def test_non_finite_time_in_stage_two_is_finite():
    controller = MseaController(ROBOT)
    state, position, velocity, time_s = _warm_state(controller, 2)
    inputs = slider_input(ROBOT, math.nan, position, velocity, reference(time_s), 2, 0.5)
    _, output = controller.step(state, inputs)
    assert _all_finite(output)


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_random_faults_never_raise_or_leak(name):
    # Corrupt one of position, velocity, reference, D on ~5 % of the ticks
    # (deterministic pattern), MSEA also through all three stages.
    fields = ["position_m", "velocity_m_per_s", "reference_position_m", "available_distance_m"]

    def corrupt(k, inputs):
        # Tick 0 is kept clean: see test_first_tick_fault.
        if k > 0 and (k * 7919) % 100 < 5:
            field = fields[k % len(fields)]
            return inputs._replace(**{field: BAD_VALUES[k % 3]})
        return inputs

    ticks = simulate(
        CONTROLLERS[name](),
        4.0,
        stage=forced_sequence,
        distance=lambda t: 0.3,
        with_obstacle=True,
        corrupt=corrupt,
    )
    for tick in ticks:
        assert _all_finite(tick.output)
        assert all(math.isfinite(value) for value in tick.state)
        assert abs(tick.output.force_N) <= ROBOT.max_force_N


@pytest.mark.parametrize("stage", [1, 2, 3])
@pytest.mark.parametrize("field", ["position_m", "velocity_m_per_s"])
def test_first_tick_fault(field, stage):
    # A fault on the very first tick gives zero force, and the following
    # good ticks are finite. (Reported: a NaN first-tick position is copied
    # into state.position_m; it is overwritten before the tank uses it.)
    controller = MseaController(ROBOT)
    state = controller.initial_state()
    inputs = slider_input(ROBOT, 0.0, 0.1, 0.5, 0.2, stage, 0.5)
    state, output = controller.step(state, inputs._replace(**{field: math.nan}))
    assert output.force_N == 0.0
    assert _all_finite(output)
    for k in range(1, 5):
        state, output = controller.step(state, inputs._replace(time_s=k * PERIOD))
        assert _all_finite(output)
        assert all(math.isfinite(value) for value in state)


# ---------------------------------------------------------------- construction


def test_state_layout():
    assert CONTROLLER_STATE_SIZE == len(ControllerState())
    state = MseaController(ROBOT).initial_state()
    assert state.stage == 1
    assert state.tank_energy_J == MseaParams().initial_tank_energy_J


@pytest.mark.parametrize(
    "build, name",
    [
        (lambda: ImpedanceController("robot"), "robot"),
        (lambda: ImpedanceController(ROBOT, SeaLimits()), "gains"),
        (lambda: SeaController(ROBOT, ImpedanceGains()), "limits"),
        (lambda: MseaController(ROBOT, SeaLimits()), "params"),
        (lambda: MseaController(None), "robot"),
    ],
)
def test_wrong_parameter_types_raise(build, name):
    with pytest.raises(ValueError, match=name):
        build()


def test_stage_two_arrival_never_speeds_the_approach_up():
    """After the braking profile, while closing in, the control force never
    pushes the robot towards the obstacle (eq. 18 with F_Cp(T) = 0, floored at
    critical damping): the closing speed does not grow again before contact.
    Stage II from 0.6 s on, with room D = 0.3 m (plan T = 0.34 s)."""
    controller = MseaController(ROBOT)
    ticks = simulate(controller, 1.6, stage=lambda t: 1 if t < 0.6 else 2, distance=lambda t: 0.3)
    entry = next(i for i, tick in enumerate(ticks) if tick.state.stage == 2)
    plan = MseaController.plan_of(ticks[entry].state, ROBOT.max_jerk_m_per_s3)
    assert plan is not None
    after = [
        tick
        for tick in ticks[entry:]
        if tick.inputs.time_s - ticks[entry].inputs.time_s > plan.duration_s
        and tick.inputs.velocity_m_per_s > 0.0
    ]
    assert len(after) > 50  # the check covers a real stretch of closing in
    # F_C = k e - b v with b = b_sat tanh(r / b_sat), r = k e / v: Remark 7's
    # saturation keeps b a little below r, so F_C = v (r - b_sat tanh(r /
    # b_sat)) <= v r^3 / (3 b_sat^2) (x - tanh x <= x^3 / 3): a few mN here.
    b_sat = MseaParams().damping_saturation_N_s_per_m
    for tick in after:
        velocity = tick.inputs.velocity_m_per_s
        spring_N = tick.output.stiffness_N_per_m * (
            tick.inputs.reference_position_m - tick.inputs.position_m
        )
        raw = max(spring_N / velocity, 0.0)
        assert tick.output.force_N <= velocity * raw**3 / (3.0 * b_sat**2) + 1e-9
    speeds = [tick.inputs.velocity_m_per_s for tick in after]
    # Without the hold, the spring pulled the robot in from about 0.2 to 0.45 m/s.
    # Measured: +2 % from the tanh deficit above.
    assert max(speeds) <= 1.05 * speeds[0]


@pytest.mark.parametrize("velocity_m_per_s", [-0.5, 0.5])
def test_stage2_ramp_target_depends_on_the_approach(velocity_m_per_s):
    """handover_closing: eq. (17) ends at k_0 moving away, at eq. (20) closing in.

    The return after a contact (Stage III -> II, robot moving away) has no
    contact ahead, so the ramp goes to k_0 as eq. (17) is written; closing in,
    it ends at the hand-over stiffness so the force has no step at contact.
    """
    controller = MseaController(
        ROBOT, dataclasses.replace(MseaParams(), stiffness_ramp_target="handover_closing")
    )
    params = controller.params
    # A large error so that eq. (20) caps the stiffness well below k_0.
    error_m = 0.4
    state = controller.initial_state()
    for time_s in (0.0, 0.5, 0.6):
        stage = 3 if time_s == 0.0 else 2
        inputs = slider_input(ROBOT, time_s, 0.0, velocity_m_per_s, error_m, stage, math.inf)
        state, output = controller.step(state, inputs)
    assert state.stage == 2
    # 0.1 s after entry the ramp (min_braking_time_s: no plan) has ended.
    handover = controller.handover_stiffness_N_per_m(MASS, error_m, velocity_m_per_s)
    assert handover < 0.5 * params.contact_stiffness_N_per_m
    expected = params.contact_stiffness_N_per_m if velocity_m_per_s < 0 else handover
    assert output.stiffness_N_per_m == pytest.approx(expected, rel=1e-12)


def test_default_stage2_ramp_target_is_the_handover_stiffness_moving_away_too():
    """The default ramps to eq. (20) whatever the sign of the velocity.

    Where the obstacle keeps coming after the robot backs off (the arm's
    human), a k_0 target would meet the next contact stiffer than eq. (20).
    """
    controller = MseaController(ROBOT)
    assert controller.params.stiffness_ramp_target == "handover"
    error_m = 0.4
    state = controller.initial_state()
    for time_s in (0.0, 0.5, 0.6):
        stage = 3 if time_s == 0.0 else 2
        inputs = slider_input(ROBOT, time_s, 0.0, -0.5, error_m, stage, math.inf)
        state, output = controller.step(state, inputs)
    handover = controller.handover_stiffness_N_per_m(MASS, error_m, -0.5)
    assert handover < 0.5 * controller.params.contact_stiffness_N_per_m
    assert output.stiffness_N_per_m == pytest.approx(handover, rel=1e-12)


@pytest.mark.parametrize("gap_m", [0.05, 0.1, 0.3])
def test_tank_gate_holds_the_floor_when_the_robot_starts_from_rest(gap_m):
    """The issue-8 gate's a_m T_R^2 term, in closed loop.

    The robot rests in Stage III with its reference gap_m ahead and the tank
    1 uJ above its floor. At v = 0 the draw predicted from the velocity
    alone, F v T_R, is 0, yet over the period the force itself accelerates
    the robot along it (dx = v T_R + a T_R^2 on the semi-implicit plant), so
    without the a_m T_R^2 term the full force passes and the exact work
    of the held force takes H below eps. With it, H never goes below eps.
    """
    eps = 0.1
    params = MseaParams(initial_tank_state=math.sqrt(2.0 * (eps + 1e-6)), min_tank_energy_J=eps)
    controller = MseaController(ROBOT, params)
    state = controller.initial_state()
    position, velocity = 0.0, 0.0
    tank_J = params.initial_tank_state**2 / 2.0
    for k in range(500):
        inputs = slider_input(ROBOT, k * PERIOD, position, velocity, gap_m, 3, math.inf)
        state, output = controller.step(state, inputs)
        assert output.tank_energy_J >= eps, k
        velocity += output.force_N / MASS * PERIOD
        new_position = position + velocity * PERIOD
        # The exact work of the zero-order-held force, independently of the
        # controller's own accounting.
        tank_J = min(tank_J - output.force_N * (new_position - position), params.tank_capacity_J)
        assert tank_J >= eps - 1e-15, k
        position = new_position
    assert position > 0.0  # the gate let some force through


def _close_on_a_wall(params, stage, start_speed_m_per_s=0.6, wall_m=0.05):
    """A point mass m_R closing on a wall ``wall_m`` ahead from 0.6 m/s, the
    reference 5 cm past the robot, the FSM held at ``stage``; returns the
    speed at the wall (m/s)."""
    controller = MseaController(ROBOT, params)
    state = controller.initial_state()
    position, velocity = 0.0, start_speed_m_per_s
    for k in range(2000):
        inputs = slider_input(
            ROBOT, k * PERIOD, position, velocity, position + 0.05, stage, wall_m - position
        )
        state, output = controller.step(state, inputs)
        velocity += output.force_N / MASS * PERIOD
        position += velocity * PERIOD
        if position >= wall_m or velocity <= 0.0:
            break
    return max(velocity, 0.0)


@pytest.mark.parametrize(("stage", "safe_energy_J"), [(2, 1.0), (3, 0.5), (3, 0.1)])
def test_the_contact_speed_limit_brings_the_touch_down_to_it(stage, safe_energy_J):
    """Stages II and III with v_c = 0.15 m/s: the robot reaches the wall at
    most about v_c (the brake is re-planned every tick, so it lags by one
    period), where the paper's law arrives at 0.27-0.6 m/s: after Stage II's
    profile nothing brakes below the E_SAFE speed sqrt(2 E_SAFE / m_R), and in
    Stage III eq. (20) switches the spring off above E_SAFE while eq. (21)'s
    critical damping of k = 0 is 0, so the mass coasts."""
    params = dataclasses.replace(MseaParams(), safe_energy_J=safe_energy_J)
    limited = dataclasses.replace(params, contact_speed_limit_m_per_s=0.15)
    free_speed = _close_on_a_wall(params, stage)
    limited_speed = _close_on_a_wall(limited, stage)
    assert free_speed > 0.25
    assert limited_speed <= 0.15 * 1.02
    assert limited_speed < 0.55 * free_speed


def test_the_contact_speed_limit_is_checked_at_construction():
    for bad in (0.0, -0.1, math.nan, 11.0):
        with pytest.raises(ValueError, match="contact_speed_limit_m_per_s"):
            MseaParams(contact_speed_limit_m_per_s=bad)
    assert MseaParams(contact_speed_limit_m_per_s=None).contact_speed_limit_m_per_s is None
