"""Property-based fuzzing of the core math with hostile inputs (issue 8).

Every core function gets huge finite values, denormals, negative distances,
NaN and +-inf, alone and in sequences of faults. The properties are the
project's runtime rules: outputs are finite (d_R saturates at
MAX_BRAKING_DISTANCE_M when the true stop is longer), forces stay bounded, and every fault
takes the safe side (d_R never below a physical lower bound of the stop,
the tank never below its floor, the FSM never relaxes within its dwell).
Examples are deterministic (the "msea" profile of conftest.py); the
safe-side bounds (the tank within [0, capacity], the force within F_m,u) run
the budgets of ``tests/hypothesis_profiles.py`` (many more examples in CI).
"""

import dataclasses
import itertools
import math
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis_profiles import safe_side

from msea_drake.core import laws, tank
from msea_drake.core.braking import (
    MAX_BRAKING_DISTANCE_M,
    MAX_BRAKING_TIME_S,
    BrakingLimits,
    braking_distance_m,
    braking_time_s,
)
from msea_drake.core.braking_plan import plan_braking
from msea_drake.core.bubble import ObstacleBubbleParams, obstacle_bubble_m
from msea_drake.core.controllers import ControllerInput, MseaController
from msea_drake.core.estimator import (
    FAIL_SAFE_ESTIMATE,
    EstimatorParams,
    empty_window,
    estimate_at_time,
    estimate_from_window,
    push_to_window,
)
from msea_drake.core.fsm import FsmState, Stage, StageSwitchingParams, next_stage, step_fsm
from msea_drake.core.metric import SafetyMetricParams, safety_metric
from msea_drake.core.params import MseaParams, RobotLimits

A_M = 100.0  # m/s^2, Section V
J_M = 1000.0  # m/s^3
PERIOD_S = 1e-3

# Every float, with the edges drawn on purpose as well.
EDGES = [1e308, -1e308, 1.7976931348623157e308, 5e-324, -5e-324, 1e-310, 2.2e-308, 0.0, -0.0]
any_float = st.one_of(st.floats(), st.sampled_from(EDGES))
finite_float = st.one_of(st.floats(allow_nan=False, allow_infinity=False), st.sampled_from(EDGES))
period_s = st.sampled_from([0.0, PERIOD_S])

LIMITS = {T: BrakingLimits(A_M, J_M, T) for T in (0.0, PERIOD_S)}
METRIC = SafetyMetricParams(LIMITS[PERIOD_S])


def _finite(*values) -> bool:
    return all(isinstance(v, float) and math.isfinite(v) for v in values)


# ---------------------------------------------------------------- braking


@settings(max_examples=1500)
@given(v0=any_float, a0=any_float, control_period_s=period_s)
def test_braking_distance_is_never_nan_and_never_below_the_stop(v0, a0, control_period_s):
    limits = LIMITS[control_period_s]
    d_R = braking_distance_m(v0, a0, limits)
    t_b = braking_time_s(v0, a0, limits)
    # Always finite, never NaN: a stop too long saturates at the cap.
    assert 0.0 <= d_R <= MAX_BRAKING_DISTANCE_M
    assert 0.0 <= t_b <= MAX_BRAKING_TIME_S
    if not (math.isfinite(v0) and math.isfinite(a0)):
        return
    if v0 > 0.0 or (v0 == 0.0 and a0 > 0.0):
        assert d_R > 0.0  # a closing motion always needs room
    if v0 > 0.0:
        # No stop with |decel| <= max(a_m, -a0) is shorter than v^2 / (2 a).
        lower_m = (v0 / (2.0 * max(A_M, -a0))) * v0
        assert d_R >= min(lower_m * (1.0 - 1e-12), MAX_BRAKING_DISTANCE_M)
    if d_R == MAX_BRAKING_DISTANCE_M:
        # Only when the stop really is that long: v0^2 / (2 a_m) ~ 1e300 m
        # needs v0 ~ 1.4e151 m/s, and the forward speed a0^2 / (2 j_m)
        # gained while shedding a0 reaches it for a0 ~ 1.7e77 m/s^2 (the
        # bound beyond the exact range is a few times the true stop).
        assert abs(v0) > 1e150 or abs(a0) > 1e76


positive_float = st.one_of(
    st.floats(min_value=5e-324, max_value=1.7976931348623157e308),
    st.sampled_from([5e-324, 1e-310, 2.2e-308, 1e-155, 1e155, 1e308, 1.7976931348623157e308]),
)


@settings(max_examples=3000)
@given(
    a_m=positive_float,
    j_m=positive_float,
    control_period_s=st.one_of(st.sampled_from([0.0, PERIOD_S]), positive_float),
    v0=finite_float,
    a0=finite_float,
    clip=st.booleans(),
)
def test_braking_distance_is_finite_and_safe_for_any_positive_limits(
    a_m, j_m, control_period_s, v0, a0, clip
):
    """Issue "Reliability and scale" item 1: a_m = 5e-324 gave +inf, 1e308 NaN.

    Over the whole range of positive finite a_m (as the per-tick override
    and as the limits), j_m and T_R, with any finite state, d_R is finite,
    never NaN, within [0, cap], > 0 for a closing motion, and never below
    the v^2 / (2 a) of the hardest braking the limits (or the measured
    deceleration) allow, unless it saturates at the cap.
    """
    policy = "clip" if clip else "brake"
    limits = BrakingLimits(a_m, j_m, control_period_s, acceleration_beyond_limit=policy)
    override = BrakingLimits(A_M, j_m, control_period_s, acceleration_beyond_limit=policy)
    for d_R in (
        braking_distance_m(v0, a0, limits),
        braking_distance_m(v0, a0, override, max_acceleration_m_per_s2=a_m),
    ):
        assert 0.0 <= d_R <= MAX_BRAKING_DISTANCE_M
        if v0 > 0.0 or (v0 == 0.0 and a0 > 0.0):
            assert d_R > 0.0
        if v0 > 0.0:
            deceleration = a_m if clip else max(a_m, -a0)
            # v0^2 / (2 a) in exact arithmetic: with a subnormal a the float
            # quotient v0 / (2 a) overflows although the product is finite.
            lower_m = Fraction(v0) ** 2 / (2 * Fraction(deceleration))
            bound_m = float(min(lower_m, Fraction(MAX_BRAKING_DISTANCE_M)))
            # Relative 1e-12, or 4 ulps where the result is subnormal (fewer digits).
            assert d_R >= min(bound_m * (1.0 - 1e-12), bound_m - 4.0 * math.ulp(bound_m))
    assert 0.0 <= braking_time_s(v0, a0, limits) <= MAX_BRAKING_TIME_S


@settings(max_examples=1000)
@given(
    a_m=positive_float,
    velocity=finite_float,
    acceleration=finite_float,
    distance=finite_float,
)
def test_safety_metric_is_finite_for_any_positive_axis_acceleration(
    a_m, velocity, acceleration, distance
):
    """a_m = F_m,u / m_u of any positive finite size gives a finite d."""
    metric = safety_metric(distance, 0.0, 0, 0.0, velocity, acceleration, METRIC, a_m)
    assert _finite(*metric[:6]), metric
    assert metric.braking_distance_m >= 0.0
    if metric.braking_distance_m >= MAX_BRAKING_DISTANCE_M:
        assert metric.safety_metric_m < 0.0  # saturated d_R: collision expected


@settings(max_examples=300)
@given(
    v0=st.floats(min_value=0.0, max_value=1e300), a0=st.floats(min_value=-1e300, max_value=1e300)
)
def test_braking_distance_is_monotone_in_speed_across_the_exact_range(v0, a0):
    # The bound used beyond the closed forms' range never undercuts them.
    limits = LIMITS[0.0]
    assert braking_distance_m(2.0 * v0, a0, limits) >= braking_distance_m(v0, a0, limits) * (
        1.0 - 1e-9
    )


# ----------------------------------------------------------------- bubble


@settings(max_examples=500)
@given(speed=any_float, angle=any_float)
def test_obstacle_bubble_is_finite_and_at_least_nominal(speed, angle):
    params = ObstacleBubbleParams()
    d_O = obstacle_bubble_m(speed, 0.02, params, angle)
    assert math.isfinite(d_O) or speed == math.inf or speed > 1e300
    assert d_O >= params.nominal_bubble_m


# -------------------------------------------------------------- estimator

ESTIMATOR = EstimatorParams()
sample = st.tuples(any_float, any_float, st.booleans())


@settings(max_examples=300)
@given(samples=st.lists(sample, max_size=40), now=any_float)
def test_estimator_survives_any_sequence_of_faults(samples, now):
    window = empty_window(ESTIMATOR.window_size)
    for time_s, range_m, valid in samples:
        window = push_to_window(*window, time_s, range_m, ESTIMATOR, valid)
        _, ranges, count = window
        assert 0 <= count <= ESTIMATOR.window_size
        # Stored ranges are clipped into [0, cap] (issue 8: no -1e30 m).
        assert all(0.0 <= r <= ESTIMATOR.range_cap_m for r in ranges[len(ranges) - count :])
        estimate = estimate_at_time(*window, now, ESTIMATOR)
        assert _finite(estimate.distance_m, estimate.closing_speed_m_per_s, estimate.sigma_m)
        if estimate != FAIL_SAFE_ESTIMATE:
            # Never farther than the cap allows (a line through the clipped
            # window cannot reach twice its largest value).
            assert estimate.distance_m <= 2.0 * ESTIMATOR.range_cap_m


@settings(max_examples=500)
@given(
    times=st.lists(any_float, min_size=5, max_size=5),
    ranges=st.lists(any_float, min_size=5, max_size=5),
    count=st.integers(0, 5),
)
def test_raw_windows_give_a_finite_estimate(times, ranges, count):
    estimate = estimate_from_window(times, ranges, count, ESTIMATOR)
    assert _finite(estimate.distance_m, estimate.closing_speed_m_per_s, estimate.sigma_m)


# ----------------------------------------------------------------- metric


@settings(max_examples=1000)
@given(
    distance=any_float,
    closing=any_float,
    samples=st.one_of(st.integers(-3, 10), any_float),
    age=any_float,
    velocity=any_float,
    acceleration=any_float,
)
def test_safety_metric_is_finite_for_any_input(
    distance, closing, samples, age, velocity, acceleration
):
    metric = safety_metric(distance, closing, samples, age, velocity, acceleration, METRIC)
    assert _finite(*metric[:6]), metric
    assert metric.perceived_distance_m <= METRIC.estimator.perception_range_m
    if not (1 <= samples < math.inf) or not math.isfinite(distance):
        # No usable estimate: the obstacle is taken as adjacent (d < 0).
        assert metric.safety_metric_m < 0.0


# ------------------------------------------------------------------- laws


@settings(max_examples=1000)
@given(error=any_float, velocity=any_float, force=any_float)
def test_laws_stay_finite_and_in_range(error, velocity, force):
    k = laws.energy_limited_stiffness_N_per_m(400.0, 10.0, 1.0, error, velocity)
    assert 0.0 <= k <= 400.0
    b = laws.power_limited_damping_N_s_per_m(1.0, k, 0.5, error, velocity, 1000.0)
    assert 0.0 <= b <= 1000.0
    b2 = laws.tracking_damping_N_s_per_m(k, error, velocity, force, 200.0)
    assert 0.0 <= b2 <= 200.0
    assert _finite(laws.impedance_force_N(k, b, error, velocity))
    assert _finite(laws.total_energy_J(1.0, k, error, velocity))


@settings(max_examples=1000)
@given(
    mass=positive_float,
    stiffness=finite_float,
    error=finite_float,
    velocity=finite_float,
)
def test_damping_laws_are_finite_for_any_effective_mass(mass, stiffness, error, velocity):
    """Issue "Reliability and scale" item 2: m_u k beyond the float range.

    b = 2 sqrt(m_u k) was +inf for m_u = 1.797e308 kg, k = 100 N/m (and the
    controller latched it in its state); it is finite (2.7e155 N s/m).
    """
    b_crit = laws.critical_damping_N_s_per_m(mass, stiffness)
    assert _finite(b_crit) and b_crit >= 0.0
    if 1e-150 < mass < 1e150 and 1e-150 < stiffness < 1e150:
        assert b_crit == pytest.approx(2.0 * math.sqrt(mass * stiffness), rel=1e-15)
    b = laws.power_limited_damping_N_s_per_m(mass, stiffness, 0.5, error, velocity)
    assert _finite(b) and b >= b_crit


def test_critical_damping_of_the_reported_overflow():
    # contact_axes [1.797e308, 100, 0, -1.5, 1.0]: m_u = 1.797e308 kg.
    assert laws.critical_damping_N_s_per_m(1.797e308, 100.0) == pytest.approx(
        2.0 * math.sqrt(1.797e308) * 10.0, rel=1e-15
    )
    assert laws.critical_damping_N_s_per_m(1.7e308, 1.7e308) == 1.7976931348623157e308


# ------------------------------------------------------------------- tank

EPS_J = 0.05


@settings(max_examples=1000)
@given(force=any_float, velocity=any_float, level=any_float)
def test_gate_is_finite_and_never_amplifies(force, velocity, level):
    command = tank.gate_force(force, velocity, level, EPS_J, PERIOD_S, A_M)
    assert _finite(command.force_N, command.predicted_power_W)
    if math.isfinite(force):
        assert abs(command.force_N) <= abs(force)
        assert command.force_N * force >= 0.0
    else:
        assert command.force_N == 0.0


@settings(max_examples=300)
@given(
    initial_J=st.floats(min_value=EPS_J, max_value=20.0),
    steps=st.lists(
        st.tuples(
            st.floats(-100.0, 100.0),  # desired force (N)
            st.floats(-3.0, 3.0),  # velocity (m/s)
            st.floats(-1.0, 1.0),  # acceleration over the period / a_m
        ),
        min_size=1,
        max_size=200,
    ),
)
def test_tank_floor_holds_for_any_motion_within_a_m(initial_J, steps):
    """Closed-loop form of the gate: the robot moves v T + a T^2, |a| <= a_m
    (a discrete plant's semi-implicit step), not just v T as predicted."""
    energy_J = initial_J
    for desired_N, velocity, fraction in steps:
        command = tank.gate_force(desired_N, velocity, energy_J, EPS_J, PERIOD_S, A_M)
        displacement_m = velocity * PERIOD_S + fraction * A_M * PERIOD_S * PERIOD_S
        energy_J = tank.charge_tank_J(energy_J, command.force_N, displacement_m, 12.5)
        assert energy_J >= EPS_J - 1e-12


@settings(max_examples=500)
@given(level=any_float, force=any_float, displacement=any_float, capacity=any_float)
def test_charge_is_always_finite(level, force, displacement, capacity):
    assert _finite(tank.charge_tank_J(level, force, displacement, capacity))


@safe_side(1000)
@given(level=any_float, force=any_float, displacement=any_float, capacity=any_float)
def test_charge_keeps_the_tank_within_its_capacity(level, force, displacement, capacity):
    """0 <= H <= H_max for any work, huge, NaN or infinite (issue 25: -1.78e308 J)."""
    energy_J = tank.charge_tank_J(level, force, displacement, capacity)
    assert _finite(energy_J) and energy_J >= 0.0
    if 0.0 <= capacity < math.inf:
        assert energy_J <= capacity


def test_charge_books_in_range_work_exactly():
    """Clipping only bites out of range: an in-range charge is H - F dx itself."""
    assert tank.charge_tank_J(5.0, 2.0, 0.5, 12.5) == 4.0
    assert tank.charge_tank_J(5.0, -2.0, 0.5, 12.5) == 6.0
    assert tank.charge_tank_J(5.0, 1e300, 1e300, 12.5) == 0.0
    assert tank.charge_tank_J(5.0, -1e300, 1e300, 12.5) == 12.5
    assert tank.charge_tank_J(5.0, math.nan, 1.0, 12.5) == 0.0


# A tick of the pure MSEA core with any input along u: finite garbage (to
# 1e300), denormals, NaN and +-inf in every field, every stage command.
core_tick = st.tuples(
    any_float,  # position
    any_float,  # velocity
    any_float,  # reference
    st.one_of(st.just(1.0), any_float),  # m_u
    st.one_of(st.just(100.0), any_float),  # F_m,u
    st.one_of(st.sampled_from([1, 2, 3, 1.0, 2.0, 3.0]), any_float),  # stage
    any_float,  # D
    any_float,  # dbar
)
MSEA_CORES = (
    MseaController(RobotLimits(), MseaParams()),
    MseaController(RobotLimits(), MseaParams(push_response="yield", max_tank_energy_J=20.0)),
)


@safe_side(150)
@given(ticks=st.lists(core_tick, min_size=1, max_size=30), which=st.sampled_from([0, 1]))
def test_msea_core_tank_and_force_stay_bounded_for_any_input(ticks, which):
    """Every tick: 0 <= H <= H_max, |F| <= F_m,u for a usable F_m,u (else 0)."""
    controller = MSEA_CORES[which]
    capacity_J = controller.params.tank_capacity_J
    state = controller.initial_state()
    for k, (x, v, x_ref, mass, max_force, stage, distance, separation) in enumerate(ticks):
        inputs = ControllerInput(
            1e-3 * k, x, v, x_ref, mass, max_force, stage, distance, separation, 0.0, 0
        )
        state, output = controller.step(state, inputs)
        assert 0.0 <= output.tank_energy_J <= capacity_J, (k, inputs, output)
        assert 0.0 <= state.tank_energy_J <= capacity_J
        assert _finite(output.force_N)
        if 0.0 < max_force < math.inf:
            assert abs(output.force_N) <= max_force, (k, inputs, output)
        else:
            assert output.force_N == 0.0


# -------------------------------------------------------------------- fsm

SWITCHING = StageSwitchingParams()


@settings(max_examples=500)
@given(stage=st.sampled_from(list(Stage)), dwell=any_float, d=any_float, force=any_float)
def test_next_stage_always_returns_a_stage(stage, dwell, d, force):
    new = next_stage(stage, dwell, d, force, SWITCHING)
    assert new in tuple(Stage)
    if not (math.isfinite(d) and math.isfinite(force)):
        assert new >= Stage.COLLISION_EXPECTED  # faults are conservative
    if new < stage:
        assert dwell >= SWITCHING.min_dwell_s  # relaxing only after the dwell


fsm_tick = st.tuples(any_float, any_float, st.booleans())
#: A repeat hold that 400 ticks of 1 ms can exercise (the default is 0.5 s).
REPEAT_HOLD = dataclasses.replace(SWITCHING, repeat_hold_s=0.08)


@settings(max_examples=300)
@given(ticks=st.lists(fsm_tick, min_size=1, max_size=400))
def test_step_fsm_never_relaxes_within_the_dwell_nor_repeats_within_the_hold(ticks):
    state = FsmState()
    last_switch_s = -math.inf
    returns = 0
    for k, (d, force, clear) in enumerate(ticks):
        now_s = k * PERIOD_S
        new = step_fsm(state, now_s, d, force, REPEAT_HOLD, obstacle_clear=clear)
        if clear:
            returns = 0
        if new.stage != state.stage:
            if new.stage < state.stage:
                assert now_s - last_switch_s >= SWITCHING.min_dwell_s - 1e-12
            if new.stage == Stage.AT_CONTACT:
                returns = 0
            elif (state.stage, new.stage) == (Stage.COLLISION_EXPECTED, Stage.FREE_MOTION):
                returns += 1
                if returns > 1:  # a later return within one approach waits the hold
                    assert now_s - last_switch_s >= REPEAT_HOLD.repeat_hold_s - 1e-12
            last_switch_s = now_s
        state = new


# ----------------------------------------------------------- braking_plan


@settings(max_examples=1000)
@given(
    velocity=any_float,
    force=any_float,
    energy=any_float,
    distance=any_float,
    mode=st.sampled_from(["exact", "literal"]),
)
def test_braking_plan_is_none_or_finite(velocity, force, energy, distance, mode):
    plan = plan_braking(velocity, force, energy, distance, 1.0, A_M, J_M, mode)
    if plan is None:
        return
    assert all(math.isfinite(value) for value in plan)
    assert min(plan.ramp_up_s, plan.plateau_s, plan.ramp_down_s) >= 0.0
    assert 0.0 <= plan.plateau_deceleration_m_per_s2 <= A_M
    for tau in itertools.islice((0.0, plan.ramp_up_s, plan.duration_s * 0.5, plan.duration_s), 4):
        assert abs(plan.force_N(tau, 1.0)) <= A_M * (1.0 + 1e-12)
