"""Tests of the dynamic safety metric, eq. (7) (msea_drake.core.metric)."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from msea_drake.core.braking import DEFAULT_NAN_SPEED_M_PER_S, BrakingLimits, braking_distance_m
from msea_drake.core.bubble import ObstacleBubbleParams, obstacle_bubble_m
from msea_drake.core.estimator import EstimatorParams
from msea_drake.core.metric import SafetyMetricParams, safety_metric

BRAKING = BrakingLimits.from_force_limit(1.0, 100.0, 1000.0, 1e-3)
PARAMS = SafetyMetricParams(braking=BRAKING)
ESTIMATOR = PARAMS.estimator
D_P = ESTIMATOR.perception_range_m  # 1.5 m
T_S = ESTIMATOR.sample_period_s  # 20 ms
NOMINAL_BUBBLE = PARAMS.bubble.nominal_bubble_m  # dbar_O = 0.05 m


def _metric(distance, closing, samples=5, age=0.0, velocity=0.5, acceleration=0.0):
    return safety_metric(distance, closing, samples, age, velocity, acceleration, PARAMS)


def test_perceived_uses_closing_speed_and_eq10_bubble():
    # d_S = 0.8 m < d_P: Remark 2, the closing speed from the range window
    # (1.2 m/s), not the robot's own 0.3 m/s, drives both bubbles.
    metric = _metric(0.8, 1.2, velocity=0.3, acceleration=2.0)
    assert metric.perceived
    assert metric.approach_speed_m_per_s == 1.2
    assert metric.perceived_distance_m == 0.8
    assert metric.braking_distance_m == braking_distance_m(1.2, 2.0, BRAKING)
    assert metric.obstacle_bubble_m == obstacle_bubble_m(1.2, T_S, PARAMS.bubble)
    assert metric.obstacle_bubble_m > NOMINAL_BUBBLE
    assert metric.braking_distance_m > 0.0


@pytest.mark.parametrize("distance", [D_P, 2.0, 100.0])
def test_not_perceived_remark_4(distance):
    # d_S >= d_P: own velocity, nominal bubble, dbar clipped at d_P.
    metric = _metric(distance, 1.2, velocity=0.3, acceleration=-1.0)
    assert not metric.perceived
    assert metric.approach_speed_m_per_s == 0.3
    assert metric.obstacle_bubble_m == NOMINAL_BUBBLE
    assert metric.perceived_distance_m == D_P
    assert metric.braking_distance_m == braking_distance_m(0.3, -1.0, BRAKING)
    assert metric.safety_metric_m == pytest.approx(
        D_P - metric.braking_distance_m - NOMINAL_BUBBLE, abs=1e-15
    )


@pytest.mark.parametrize("closing", [math.nan, math.inf, -math.inf])
def test_perceived_with_bad_closing_speed_falls_back_to_own_velocity(closing):
    metric = _metric(0.8, closing, velocity=0.4)
    assert metric.perceived
    assert metric.approach_speed_m_per_s == 0.4
    assert math.isfinite(metric.safety_metric_m)


def test_single_sample_uses_own_velocity():
    # One sample has no slope (the estimator reports 0): Remark 4 speed.
    metric = _metric(0.8, 0.0, samples=1, velocity=0.7)
    assert metric.perceived
    assert metric.approach_speed_m_per_s == 0.7


IMMEDIATE_FAIL_SAFE = SafetyMetricParams(
    braking=BRAKING, estimator=EstimatorParams(unseen_human_speed_m_per_s=None)
)


@pytest.mark.parametrize(
    "samples, age, distance, params",
    [
        (0, 0.0, 1.0, PARAMS),  # no estimate yet
        (5, 3.0 * T_S + 1e-6, 1.0, IMMEDIATE_FAIL_SAFE),  # stale, v_h None
        (5, math.nan, 1.0, PARAMS),  # unknown age
        (5, math.inf, 1.0, PARAMS),
        (5, 0.0, math.nan, PARAMS),  # unusable estimate
        (5, 0.0, math.inf, PARAMS),
        (5, 0.0, -math.inf, PARAMS),
        (5, 1.0, 1.0, PARAMS),  # stale for 1 s: (2.0 + 0.6) m/s x 1 s > 1 m
    ],
)
def test_fail_safe_without_fresh_data(samples, age, distance, params):
    # d_S is treated as 0 (obstacle adjacent): d < 0, so the FSM expects a
    # collision; the bubble is eq. (10) at the robot's speed, not nominal.
    metric = safety_metric(distance, 1.0, samples, age, 0.6, 0.0, params)
    assert not metric.perceived
    assert metric.perceived_distance_m == 0.0
    assert metric.approach_speed_m_per_s == 0.6
    assert metric.obstacle_bubble_m == obstacle_bubble_m(0.6, T_S, PARAMS.bubble)
    assert metric.safety_metric_m < 0.0
    assert metric.available_distance_m < 0.0


def test_a_stale_estimate_keeps_its_distance_less_the_closable_gap():
    # Issue 29, "Unseen is not free": past max_sample_age_s the held d_S is
    # read less (v_h + the robot's approach speed) x age, not as 0 at once.
    age = 3.0 * T_S + 1e-6
    metric = _metric(1.0, 1.0, age=age, velocity=0.6)
    expected = 1.0 - (ESTIMATOR.unseen_human_speed_m_per_s + 0.6) * age
    assert not metric.perceived
    assert metric.perceived_distance_m == pytest.approx(expected, abs=1e-12)
    assert metric.approach_speed_m_per_s == 0.6  # Remark 4: not perceived
    # A receding robot adds nothing; the estimate beyond d_P starts at d_P.
    receding = _metric(1.0, 1.0, age=age, velocity=-0.6)
    assert receding.perceived_distance_m == pytest.approx(
        1.0 - ESTIMATOR.unseen_human_speed_m_per_s * age, abs=1e-12
    )
    far = _metric(10.0, 0.0, age=age, velocity=0.0)
    assert far.perceived_distance_m == pytest.approx(
        D_P - ESTIMATOR.unseen_human_speed_m_per_s * age, abs=1e-12
    )


@settings(max_examples=300, deadline=None)
@given(
    true_gap_m=st.floats(0.0, 2.0),
    human_speed=st.floats(0.0, 2.0),
    robot_speed=st.floats(-1.0, 1.0),
    noise_m=st.floats(0.0, 0.015),
    age_s=st.floats(3.0 * T_S + 1e-6, 0.5),
)
def test_a_stale_distance_never_exceeds_the_true_gap(
    true_gap_m, human_speed, robot_speed, noise_m, age_s
):
    # The estimate at the last sample is a 3-sigma lower bound (here: the
    # true gap then, less noise); since, the person approached at most at
    # v_h and the robot at its (constant) speed. The distance eq. (7) reads
    # is then never above the gap now, and never below 0.
    gap_now = true_gap_m - (human_speed + robot_speed) * age_s
    if gap_now < 0.0:
        return  # the two would have met: nothing to bound
    estimate = true_gap_m - noise_m
    metric = _metric(estimate, 0.0, age=age_s, velocity=robot_speed)
    assert 0.0 <= metric.perceived_distance_m <= gap_now + 1e-12
    assert metric.perceived_distance_m <= max(min(estimate, D_P), 0.0)


def test_sample_at_the_age_limit_is_fresh():
    metric = _metric(1.0, 1.0, age=ESTIMATOR.max_sample_age_s)
    assert metric.perceived
    assert metric.perceived_distance_m == 1.0


def test_moving_away_has_no_braking_bubble():
    # Remark 1: d_R = 0 when moving away.
    metric = _metric(0.8, -0.5, velocity=-0.5, acceleration=-1.0)
    assert metric.braking_distance_m == 0.0
    assert metric.safety_metric_m == pytest.approx(0.8 - metric.obstacle_bubble_m, abs=1e-15)


# Finite values within physical reach (|a| <= 1e6 m/s^2, |v| <= 1e3 m/s)
# plus the non-finite ones; absurd finite values: see
# test_absurd_finite_acceleration_keeps_the_metric_finite.
specials = st.sampled_from([math.nan, math.inf, -math.inf])


def _values(low, high):
    return st.one_of(st.floats(min_value=low, max_value=high), specials)


@settings(deadline=None, derandomize=True, max_examples=500)
@given(
    distance=_values(-1.0, 5.0),
    closing=_values(-1e3, 1e3),
    samples=st.integers(min_value=0, max_value=5),
    age=_values(0.0, 0.2),
    velocity=_values(-1e3, 1e3),
    acceleration=_values(-1e6, 1e6),
)
def test_eq7_identity_and_finiteness(distance, closing, samples, age, velocity, acceleration):
    metric = safety_metric(distance, closing, samples, age, velocity, acceleration, PARAMS)
    assert all(math.isfinite(value) for value in metric[:6])
    # The speed used is the closing speed or the robot's own (a NaN robot
    # velocity is read as braking.py's worst-case fault speed, and speeds are
    # clipped at the metric's 1000 m/s sanity bound).
    own_speed = DEFAULT_NAN_SPEED_M_PER_S if math.isnan(velocity) else velocity
    own_speed = min(max(own_speed, -1000.0), 1000.0)
    assert metric.approach_speed_m_per_s in (own_speed, closing)
    # Eq. (7): d = dbar - (d_R + d_O); rounding of two operations on values
    # below ~100 m: 1e-12 m is ~50 ulp.
    assert metric.safety_metric_m == pytest.approx(
        metric.perceived_distance_m - (metric.braking_distance_m + metric.obstacle_bubble_m),
        abs=1e-12,
    )
    assert metric.available_distance_m == pytest.approx(
        metric.perceived_distance_m - metric.obstacle_bubble_m, abs=1e-12
    )
    assert metric.perceived_distance_m <= D_P  # dbar = min(d_S, d_P)
    assert metric.braking_distance_m >= 0.0
    assert metric.obstacle_bubble_m >= NOMINAL_BUBBLE
    if metric.perceived:
        assert metric.perceived_distance_m == distance


@settings(deadline=None, derandomize=True, max_examples=300)
@given(
    near=st.floats(min_value=0.0, max_value=1.4),
    far=st.floats(min_value=0.0, max_value=1.4),
    closing=st.floats(min_value=-3.0, max_value=3.0),
    velocity=st.floats(min_value=-3.0, max_value=3.0),
)
def test_metric_is_monotone_in_the_distance(near, far, closing, velocity):
    # Same speeds, larger measured gap: never a smaller d.
    near, far = sorted((near, far))
    assert (
        _metric(near, closing, velocity=velocity).safety_metric_m
        <= _metric(far, closing, velocity=velocity).safety_metric_m
    )


@pytest.mark.parametrize("velocity, acceleration", [(0.5, 1e200), (1e200, 0.0), (0.5, 1e100)])
def test_absurd_finite_acceleration_keeps_the_metric_finite(velocity, acceleration):
    metric = _metric(0.8, 0.0, samples=1, velocity=velocity, acceleration=acceleration)
    assert all(math.isfinite(value) for value in metric[:5])


def test_params_type_checks():
    with pytest.raises(ValueError, match="braking"):
        SafetyMetricParams(braking=None)
    with pytest.raises(ValueError, match="bubble"):
        SafetyMetricParams(braking=BRAKING, bubble=EstimatorParams())
    with pytest.raises(ValueError, match="estimator"):
        SafetyMetricParams(braking=BRAKING, estimator=ObstacleBubbleParams())


@pytest.mark.parametrize(
    "velocity, acceleration, a_m",
    [(0.39, 0.0, 5e-324), (2.47, 1e155, 1e308), (0.39, 0.0, 1e-300)],
)
def test_extreme_axis_acceleration_gives_a_finite_negative_metric(velocity, acceleration, a_m):
    # Issue "Reliability and scale" item 1: d was -inf or NaN. With such an
    # a_m the stop is longer than any perception range: d < 0, finite.
    metric = safety_metric(1.0, 0.0, 1, 0.0, velocity, acceleration, PARAMS, a_m)
    assert metric.perceived
    assert all(math.isfinite(value) for value in metric[:6]), metric
    assert metric.braking_distance_m > D_P
    assert metric.safety_metric_m < 0.0


def test_saturated_braking_distance_beats_any_perception_range():
    # Even with d_P above the cap, a saturated d_R leaves d < 0 (finite).
    params = SafetyMetricParams(
        braking=BRAKING, estimator=EstimatorParams(perception_range_m=1.5e308)
    )
    metric = safety_metric(1e308, 0.0, 1, 0.0, 0.39, 0.0, params, 5e-324)
    assert metric.perceived and metric.braking_distance_m >= 1.5e308
    assert math.isfinite(metric.safety_metric_m) and metric.safety_metric_m < 0.0
