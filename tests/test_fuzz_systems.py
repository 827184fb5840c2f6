"""Fuzzing the LeafSystems through FixValue inputs (issue 8).

Each system gets hostile inputs on every port (NaN, +-inf, huge finite
values, denormals, negative distances) and one periodic update is forced.
It must not raise and must emit finite outputs; the controller's force must
stay within F_m. Where a system still fails, the test is a strict xfail that
names the file and the fix (these files are restructured separately).

The safe-side tests (issue 25) use the budgets of
``tests/hypothesis_profiles.py`` (many more examples in CI): whatever the
input, |F_C| stays within the actuator's declared limit, the tank within
[0, its capacity], and every measurement out of its physical range is
flagged on the system's output port, counted, and answered by the safe
action.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis_profiles import safe_side

from msea_drake.core import tank
from msea_drake.core.braking import BrakingLimits
from msea_drake.core.controllers import ImpedanceController, MseaController, SeaController
from msea_drake.core.estimator import EstimatorParams
from msea_drake.core.fsm import StageSwitchingParams
from msea_drake.core.metric import SafetyMetricParams
from msea_drake.core.params import RobotLimits
from msea_drake.scenes.slider.scenario import load_scenario
from msea_drake.systems.controller import TankImpedanceController
from msea_drake.systems.perception import PerceptionEstimator
from msea_drake.systems.stage_fsm import DECISION_FIELDS, StageFsm

EDGES = [1e308, -1e308, 5e-324, -5e-324, 1e-310, 0.0, math.nan, math.inf, -math.inf]
hostile = st.one_of(st.floats(), st.sampled_from(EDGES))
ROBOT = RobotLimits()
METRIC = SafetyMetricParams(BrakingLimits.from_force_limit(1.0, 100.0, 1000.0, 1e-3))


def _update(system, context):
    """Runs the system's (unique) periodic discrete update once, into the context."""
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))


def _all_finite(system, context) -> bool:
    for index in range(system.num_output_ports()):
        port = system.get_output_port(index)
        if not np.all(np.isfinite(port.Eval(context))):
            return False
    return True


@settings(max_examples=200)
@given(samples=st.lists(st.tuples(hostile, hostile), min_size=1, max_size=12))
def test_perception_estimator_with_hostile_ranges(samples):
    system = PerceptionEstimator(EstimatorParams())
    context = system.CreateDefaultContext()
    for k, (range_m, valid) in enumerate(samples):
        context.SetTime(0.02 * k)
        system.GetInputPort("range_m").FixValue(context, [range_m])
        system.GetInputPort("range_valid").FixValue(context, [valid])
        _update(system, context)
        assert _all_finite(system, context)


@safe_side(200)
@given(
    samples=st.lists(
        st.tuples(
            st.one_of(st.floats(-2.0, 2.0), hostile),
            st.one_of(st.sampled_from([0.0, 1.0]), hostile),
        ),
        min_size=1,
        max_size=12,
    )
)
def test_perception_estimator_flags_and_answers_out_of_range_readings(samples):
    """A valid NaN, or a reading below -d_P (issue 25): flagged, counted, fail-safe.

    The estimate of that sensor period is the fail-safe one (distance 0, no
    samples: eq. (7) then expects a collision), and the reading never enters
    the window. Readings in [-d_P, 0), +-inf and dropped samples are not
    faults (the estimator's sample policy).
    """
    params = EstimatorParams()
    system = PerceptionEstimator(params)
    assert system.min_range_m == -params.perception_range_m
    context = system.CreateDefaultContext()
    count = 0
    for k, (range_m, valid) in enumerate(samples):
        context.SetTime(0.02 * k)
        system.GetInputPort("range_m").FixValue(context, [range_m])
        system.GetInputPort("range_valid").FixValue(context, [valid])
        window_before = context.get_discrete_state(0).get_value().copy()
        _update(system, context)
        bad = valid > 0.5 and (math.isnan(range_m) or -math.inf < range_m < system.min_range_m)
        assert system.GetOutputPort("measurement_out_of_range").Eval(context)[0] == float(bad)
        count += bad
        assert system.GetOutputPort("num_measurements_out_of_range").Eval(context)[0] == count
        assert system.num_measurements_out_of_range(context) == count
        if bad:
            distance, _, _, num_samples, _ = system.GetOutputPort("estimate").Eval(context)
            assert distance == 0.0 and num_samples == 0.0  # the fail-safe estimate
            assert np.array_equal(context.get_discrete_state(0).get_value(), window_before)
        assert _all_finite(system, context)


def test_perception_estimator_refuses_a_positive_minimum_range():
    with pytest.raises(ValueError, match=r"min_range_m = 0.1 is out of range"):
        PerceptionEstimator(EstimatorParams(), min_range_m=0.1)


def _fix_fsm_inputs(system, context, perception, state, force, contact, mass=1.0):
    """The slider's identity axis with a hostile state; a = (F_C + F_I) / m."""
    system.GetInputPort("perception").FixValue(context, perception)
    system.GetInputPort("contact_axes").FixValue(context, [mass, 100.0, state[0], state[1], 0.0])
    system.GetInputPort("approach_acceleration_m_per_s2").FixValue(
        context, [tank.finite_product(force + contact, 1.0)]
    )
    system.GetInputPort("interaction_force_N").FixValue(context, [contact])


@settings(max_examples=200)
@given(
    perception=st.lists(hostile, min_size=5, max_size=5),
    state=st.lists(hostile, min_size=2, max_size=2),
    force=hostile,
    contact=hostile,
)
def test_stage_fsm_with_hostile_inputs(perception, state, force, contact):
    system = StageFsm(METRIC, StageSwitchingParams(), 1e-3)
    context = system.CreateDefaultContext()
    context.SetTime(0.5)
    _fix_fsm_inputs(system, context, perception, state, force, contact)
    _update(system, context)
    assert _all_finite(system, context)
    assert system.GetOutputPort("stage").Eval(context)[0] in (1.0, 2.0, 3.0)


@settings(max_examples=200)
@given(
    perception=st.lists(hostile, min_size=5, max_size=5).filter(
        lambda values: math.isfinite(values[3])
    ),
    state=st.lists(hostile, min_size=2, max_size=2),
    force=hostile,
    contact=hostile,
)
def test_stage_fsm_with_hostile_inputs_but_a_finite_sample_count(perception, state, force, contact):
    """Everything but the sample count: no exception, finite outputs."""
    system = StageFsm(METRIC, StageSwitchingParams(), 1e-3)
    context = system.CreateDefaultContext()
    context.SetTime(0.5)
    _fix_fsm_inputs(system, context, perception, state, force, contact)
    _update(system, context)
    assert _all_finite(system, context)


@safe_side(100)
@given(
    ticks=st.lists(
        st.tuples(
            st.lists(hostile, min_size=5, max_size=5),  # perception
            st.lists(hostile, min_size=2, max_size=2),  # x, v along u
            st.one_of(st.floats(-2e4, 2e4), hostile),  # F_I
        ),
        min_size=1,
        max_size=10,
    )
)
def test_stage_fsm_flags_a_force_out_of_the_sensor_range(ticks):
    """|F_I| above the force sensor's range, or not finite (issue 25).

    Flagged on measurement_out_of_range (from the input), counted per tick,
    and answered by the conservative stage, contact (Stage III), which such
    a reading never releases.
    """
    system = StageFsm(METRIC, StageSwitchingParams(), 1e-3)
    limit_N = system.max_interaction_force_N
    context = system.CreateDefaultContext()
    count = 0
    for k, (perception, state, contact) in enumerate(ticks):
        context.SetTime(0.5 + 1e-3 * k)
        _fix_fsm_inputs(system, context, perception, state, 0.0, contact)
        bad = not abs(contact) <= limit_N
        assert system.GetOutputPort("measurement_out_of_range").Eval(context)[0] == float(bad)
        _update(system, context)
        count += bad
        assert system.GetOutputPort("num_measurements_out_of_range").Eval(context)[0] == count
        assert system.num_measurements_out_of_range(context) == count
        if bad:
            assert system.GetOutputPort("stage").Eval(context)[0] == 3.0, (k, contact)
        assert _all_finite(system, context)


def test_stage_fsm_refuses_a_bad_force_sensor_range():
    with pytest.raises(ValueError, match=r"max_interaction_force_N = -1.0 is out of range"):
        StageFsm(METRIC, StageSwitchingParams(), 1e-3, max_interaction_force_N=-1.0)


CORES = {
    "IC": ImpedanceController(ROBOT),
    "SEA": SeaController(ROBOT),
    "MSEA": MseaController(ROBOT),
}


controller_ticks = st.lists(
    st.tuples(hostile, hostile, hostile, st.sampled_from([1.0, 2.0, 3.0, math.nan]), hostile),
    min_size=1,
    max_size=6,
)


def _controller_ticks(name, ticks):
    """Yields (system, context, force) after each tick's update."""
    system = TankImpedanceController(CORES[name])
    context = system.CreateDefaultContext()
    for k, (position, velocity, reference, stage, distance) in enumerate(ticks):
        context.SetTime(1e-3 * k)
        system.GetInputPort("contact_axes").FixValue(
            context, [ROBOT.mass_kg, ROBOT.max_force_N, position, velocity, reference]
        )
        decision = [0.0] * len(DECISION_FIELDS)
        decision[0] = stage
        decision[DECISION_FIELDS.index("available_distance_m")] = distance
        system.GetInputPort("decision").FixValue(context, decision)
        force = system.GetOutputPort("force_N").Eval(context)[0]
        _update(system, context)
        yield system, context, force


@pytest.mark.parametrize("name", list(CORES))
@settings(max_examples=150)
@given(ticks=controller_ticks)
def test_controller_force_is_finite_and_bounded(name, ticks):
    for system, context, force in _controller_ticks(name, ticks):
        assert math.isfinite(force) and abs(force) <= ROBOT.max_force_N
        assert math.isfinite(system.GetOutputPort("tank_energy_J").Eval(context)[0])


@pytest.mark.parametrize(
    "name",
    [
        "IC",
        "SEA",
        "MSEA",
    ],
)
@settings(max_examples=150)
@given(ticks=controller_ticks)
def test_controller_telemetry_is_finite(name, ticks):
    for system, context, _ in _controller_ticks(name, ticks):
        assert _all_finite(system, context)


LIMIT_N = ROBOT.max_force_N  # the slider actuator's F_m, declared to the controller
axis_row = st.tuples(
    st.one_of(st.just(ROBOT.mass_kg), hostile),  # m_u
    st.one_of(st.just(LIMIT_N), st.floats(0.0, 1e300), hostile),  # F_m,u
    hostile,  # position
    hostile,  # velocity
    hostile,  # reference
)
declared_ticks = st.lists(
    st.tuples(axis_row, st.sampled_from([1.0, 2.0, 3.0, math.nan]), hostile),
    min_size=1,
    max_size=8,
)


def _axis_fault(row) -> bool:
    mass, max_force, position, velocity, reference = row
    return not (
        math.isfinite(position)
        and math.isfinite(velocity)
        and math.isfinite(reference)
        and 0.0 < mass < math.inf
        and 0.0 < max_force <= LIMIT_N
    )


# Every controller of the package, the baselines SSM and PFL with the paper
# scenario's parameters (PFL runs on the arm; its law is the same along u).
_PAPER_STACK = load_scenario().stack_config()
SAFE_SIDE_CORES = {
    **CORES,
    "SSM": _PAPER_STACK.make_controller("SSM"),
    "PFL": _PAPER_STACK.make_controller("PFL"),
}


@pytest.mark.parametrize("name", list(SAFE_SIDE_CORES))
@safe_side(150)
@given(ticks=declared_ticks)
def test_controller_safe_side_for_any_axis_row(name, ticks):
    """|F_C| <= the declared F_m, 0 <= H <= H_max, faults flagged and counted.

    Issue 25: F_m,u up to 1e300 on the input gave |F_C| up to 1.8e308 N. The
    safe action of a row that cannot be used (a non-finite state, a mass or
    F_m,u that is not a positive number) is zero force, and the tank is not
    charged on such a tick.
    """
    core = SAFE_SIDE_CORES[name]
    capacity_J = core.params.tank_capacity_J if core.has_tank else 0.0
    system = TankImpedanceController(core, max_force_N=LIMIT_N)
    context = system.CreateDefaultContext()
    faults = 0
    for k, (row, stage, distance) in enumerate(ticks):
        context.SetTime(1e-3 * k)
        system.GetInputPort("contact_axes").FixValue(context, list(row))
        decision = [0.0] * len(DECISION_FIELDS)
        decision[0] = stage
        decision[DECISION_FIELDS.index("available_distance_m")] = distance
        system.GetInputPort("decision").FixValue(context, decision)
        tank_before_J = system.GetOutputPort("tank_energy_J").Eval(context)[0]
        force = system.GetOutputPort("force_N").Eval(context)[0]
        assert math.isfinite(force) and abs(force) <= LIMIT_N, (k, row, force)
        fault = _axis_fault(row)
        assert system.GetOutputPort("input_fault").Eval(context)[0] == float(fault), (k, row)
        mass, max_force, position, velocity, _ = row
        usable = (
            math.isfinite(position)
            and math.isfinite(velocity)
            and 0.0 < mass < math.inf
            and max_force > 0.0
        )
        _update(system, context)
        faults += fault
        assert system.GetOutputPort("num_input_faults").Eval(context)[0] == faults
        assert system.num_input_faults(context) == faults
        tank_J = system.GetOutputPort("tank_energy_J").Eval(context)[0]
        assert 0.0 <= tank_J <= capacity_J, (k, row, tank_J)
        if not usable:
            assert force == 0.0, (k, row, force)  # the safe action
            assert tank_J == tank_before_J  # no charge on a faulted tick
        assert _all_finite(system, context)


def test_controller_refuses_a_bad_actuator_limit():
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match=r"max_force_N = .* (must be > 0|must be a finite)"):
            TankImpedanceController(CORES["MSEA"], max_force_N=bad)
    assert TankImpedanceController(CORES["MSEA"]).max_force_N is None


def test_controller_clamps_a_huge_force_limit_input_to_the_declared_one():
    """F_m,u = 1e300 with a 1 m error: F_C = F_m (the clamp), flagged."""
    system = TankImpedanceController(CORES["IC"], max_force_N=LIMIT_N)
    context = system.CreateDefaultContext()
    system.GetInputPort("contact_axes").FixValue(context, [1.0, 1e300, 0.0, 0.0, 1e6])
    system.GetInputPort("decision").FixValue(context, [1.0] + [0.0] * (len(DECISION_FIELDS) - 1))
    assert system.GetOutputPort("force_N").Eval(context)[0] == LIMIT_N
    assert system.GetOutputPort("input_fault").Eval(context)[0] == 1.0
    # In range: no fault, the law's own force.
    system.GetInputPort("contact_axes").FixValue(context, [1.0, LIMIT_N, 0.0, 0.0, 0.1])
    assert system.GetOutputPort("input_fault").Eval(context)[0] == 0.0
    assert system.GetOutputPort("force_N").Eval(context)[0] == pytest.approx(10.0)


@pytest.mark.parametrize(
    "max_force_N, velocity, acceleration",
    [(5e-324, 0.39, 0.0), (1e308, 2.47, 1e155)],
)
def test_stage_fsm_with_an_extreme_axis_acceleration(max_force_N, velocity, acceleration):
    """Issue "Reliability and scale" item 1: a_m = F_m / m of 5e-324 or 1e308.

    d_R was +inf or NaN, so d was -inf or NaN; now d is finite and negative
    (the stop is longer than any perception range: Stage II).
    """
    system = StageFsm(METRIC, StageSwitchingParams(), 1e-3)
    context = system.CreateDefaultContext()
    context.SetTime(0.5)
    # A fresh single sample 1 m away: d < 0 only through d_R.
    system.GetInputPort("perception").FixValue(context, [1.0, 0.0, 0.0, 1.0, 0.5])
    system.GetInputPort("contact_axes").FixValue(context, [1.0, max_force_N, 0.0, velocity, 0.0])
    system.GetInputPort("approach_acceleration_m_per_s2").FixValue(context, [acceleration])
    system.GetInputPort("interaction_force_N").FixValue(context, [0.0])
    _update(system, context)
    assert _all_finite(system, context)
    assert system.GetOutputPort("safety_metric_m").Eval(context)[0] < 0.0
    assert system.GetOutputPort("stage").Eval(context)[0] == 2.0


@pytest.mark.parametrize("name", list(CORES))
def test_controller_damping_stays_finite_for_a_huge_effective_mass(name):
    """Issue "Reliability and scale" item 2: m_u k overflowed 2 sqrt(m_u k).

    contact_axes [1.797e308, 100, 0, -1.5, 1.0] in Stage II gave
    damping_N_s_per_m = +inf in the output and the telemetry, and the inf
    stayed in the state for the next ticks (the blend floor of a switch
    reads it). Every tick, with that axis and afterwards, is finite.
    """
    system = TankImpedanceController(CORES[name])
    context = system.CreateDefaultContext()
    axes = [[1.797e308, 100.0, 0.0, -1.5, 1.0]] * 3 + [[ROBOT.mass_kg, 100.0, 0.0, 0.5, 1.0]] * 3
    stages = [2.0, 2.0, 3.0, 3.0, 1.0, 1.0]
    for k, (axis, stage) in enumerate(zip(axes, stages, strict=True)):
        context.SetTime(1e-3 * k)
        system.GetInputPort("contact_axes").FixValue(context, axis)
        decision = [0.0] * len(DECISION_FIELDS)
        decision[0] = stage
        decision[DECISION_FIELDS.index("available_distance_m")] = 1.0
        system.GetInputPort("decision").FixValue(context, decision)
        assert _all_finite(system, context), k
        _update(system, context)
        state = context.get_discrete_state()
        for group in range(state.num_groups()):
            assert np.all(np.isfinite(state.get_vector(group).get_value())), (k, group)
        assert _all_finite(system, context), k


# The StageFsm's shortcut (msea_drake.core.metric.critical_safety_metric):
# obstacles seen beyond d_P with fresh data skip eq. (7) when a lower bound
# of their d already loses. The decision must equal the full evaluation's.
_SHORTCUT_PARAMS = (
    SafetyMetricParams(
        BrakingLimits.from_force_limit(1.0, 100.0, 1000.0, 1e-3),
        estimator=EstimatorParams(sample_period_s=0.01, perception_range_m=0.3),
    ),
    SafetyMetricParams(
        BrakingLimits.from_force_limit(2.0, 60.0, 500.0, 1e-3, acceleration_beyond_limit="clip"),
        estimator=EstimatorParams(sample_period_s=0.01, perception_range_m=0.3),
    ),
    METRIC,
)
_distance = st.one_of(
    st.floats(-0.5, 2.0), st.sampled_from([0.3, 0.2999999, 0.3000001, 1.5, math.nan, math.inf])
)
_speed = st.one_of(st.floats(-3.0, 3.0), st.floats(-2e3, 2e3), st.sampled_from(EDGES))
_a_max = st.one_of(
    st.floats(1e-3, 1e4), st.sampled_from([None, math.nan, 0.0, -1.0, math.inf, 5e-324, 1e300])
)
_obstacle = st.tuples(
    _distance,
    _speed,
    st.sampled_from([0, 1, 2, 5]),
    st.one_of(st.floats(0.0, 0.05), st.sampled_from([0.03, 1e9])),
    _speed,
    st.one_of(st.floats(-100.0, 100.0), st.floats(-1e6, 1e6), st.sampled_from(EDGES)),
    _a_max,
    st.integers(0, len(_SHORTCUT_PARAMS) - 1),
)


@settings(max_examples=2000, deadline=None)
@given(obstacles=st.lists(_obstacle, min_size=1, max_size=14))
def test_fsm_shortcut_gives_the_full_evaluation_decision(obstacles):
    from msea_drake.core.metric import critical_safety_metric

    inputs = [row[:7] for row in obstacles]
    params = tuple(_SHORTCUT_PARAMS[row[7]] for row in obstacles)
    full = critical_safety_metric(inputs, params, shortcut=False)
    fast = critical_safety_metric(inputs, params, shortcut=True)
    assert fast[0] == full[0]
    # Bit for bit (tuples of floats compare NaN unequal, so via repr).
    assert repr(fast[1]) == repr(full[1])
    # With the StageFsm's bubble memos (one per obstacle, with its fixed
    # params): cold, warm, and warm from other rows (the rows rotated).
    memos = [[(math.nan, math.nan)] for _ in inputs]
    for _ in range(2):
        memoized = critical_safety_metric(inputs, params, bubble_memos=memos)
        assert memoized[0] == full[0] and repr(memoized[1]) == repr(full[1])
    shifted = inputs[1:] + inputs[:1]
    expected = critical_safety_metric(shifted, params, shortcut=False)
    memoized = critical_safety_metric(shifted, params, bubble_memos=memos)
    assert memoized[0] == expected[0] and repr(memoized[1]) == repr(expected[1])


@settings(max_examples=3000, deadline=None)
@given(
    speed=st.one_of(st.floats(-1e3, 1e3), st.floats(-1e-6, 1e-6)),
    acceleration_ratio=st.one_of(st.floats(-1e3, 1e3), st.floats(-2.0, 2.0)),
    a_max=st.floats(1e-3, 1e5),
    jerk_ratio=st.floats(1e-2, 1e4),
    period_s=st.sampled_from([0.0, 1e-4, 1e-3, 1e-2]),
    clip=st.booleans(),
)
def test_fsm_shortcut_bound_is_above_the_braking_distance(
    speed, acceleration_ratio, a_max, jerk_ratio, period_s, clip
):
    from msea_drake.core.braking import braking_distance_m
    from msea_drake.core.metric import _braking_upper_bound_m

    limits = BrakingLimits(
        max_acceleration_m_per_s2=1.0,
        max_jerk_m_per_s3=jerk_ratio * a_max,
        control_period_s=period_s,
        acceleration_beyond_limit="clip" if clip else "brake",
    )
    acceleration = acceleration_ratio * a_max
    travel = braking_distance_m(speed, acceleration, limits, max_acceleration_m_per_s2=a_max)
    assert travel <= _braking_upper_bound_m(speed, acceleration, a_max, limits)


def test_fsm_shortcut_skips_a_far_obstacle_and_keeps_a_fast_one_critical():
    from msea_drake.core import metric as metric_module

    params = (_SHORTCUT_PARAMS[0],) * 3
    # 0: perceived at 0.1 m; 1: fresh at 0.5 m, still; 2: fresh at 0.5 m,
    # the robot closing on it at 3 m/s with a_m = 1 m/s^2 (d_R >> d_P).
    inputs = [
        (0.1, 0.0, 5, 0.0, 0.0, 0.0, 100.0),
        (0.5, 0.0, 5, 0.0, 0.0, 0.0, 100.0),
        (0.5, 0.0, 5, 0.0, 3.0, 0.0, 1.0),
    ]
    calls = []
    original = metric_module.safety_metric

    def counting(*args):
        calls.append(args[0])
        return original(*args)

    metric_module.safety_metric = counting
    try:
        index, metric = metric_module.critical_safety_metric(inputs, params)
    finally:
        metric_module.safety_metric = original
    assert index == 2 and metric.safety_metric_m < 0.0  # not perceived, yet critical
    assert len(calls) == 2  # the still one at 0.5 m was skipped
    assert (index, metric) == metric_module.critical_safety_metric(inputs, params, shortcut=False)


_finite_row = st.tuples(
    st.floats(-0.2, 1.0),  # d_S
    st.floats(-2.0, 2.0),  # closing speed
    st.sampled_from([0.0, 1.0, 3.0, 5.0]),  # samples
    st.floats(0.45, 0.5),  # newest sample time (now 0.5 s; stale beyond 0.03 s)
    st.floats(0.5, 5.0),  # m_u
    st.floats(1.0, 200.0),  # F_m,u
    st.floats(-1.0, 1.0),  # v_u
    st.floats(-50.0, 50.0),  # approach acceleration
)


@settings(max_examples=150, deadline=None)
@given(rows=st.lists(_finite_row, min_size=3, max_size=11), force=st.floats(0.0, 1.0))
def test_stage_fsm_decision_with_and_without_the_shortcut(rows, force):
    """The StageFsm's decision with the shortcut and memos equals the full loop's."""
    params = _SHORTCUT_PARAMS[0]
    outputs = []
    for shortcut in (True, False):
        system = StageFsm(params, StageSwitchingParams(), 1e-3, num_obstacles=len(rows))
        assert system._shortcut  # on from 3 obstacles
        system._shortcut = shortcut
        context = system.CreateDefaultContext()
        context.SetTime(0.5)
        system.GetInputPort("perception").FixValue(
            context, [value for row in rows for value in (row[0], row[1], 0.0, row[2], row[3])]
        )
        system.GetInputPort("contact_axes").FixValue(
            context, [value for row in rows for value in (row[4], row[5], 0.0, row[6], 0.0)]
        )
        system.GetInputPort("approach_acceleration_m_per_s2").FixValue(
            context, [row[7] for row in rows]
        )
        system.GetInputPort("interaction_force_N").FixValue(context, [force])
        decisions = []
        for _ in range(2):  # the second tick with warm memos
            _update(system, context)
            decisions.append(system.GetOutputPort("decision").Eval(context).tolist())
        outputs.append(decisions)
    assert repr(outputs[0]) == repr(outputs[1])
