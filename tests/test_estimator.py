"""Tests of the eq. (11) range estimator (msea_drake.core.estimator)."""

import math

import numpy as np
import pytest

from msea_drake.core.estimator import (
    FAIL_SAFE_ESTIMATE,
    EstimatorParams,
    RangeEstimate,
    RangeEstimator,
    empty_window,
    estimate_at_time,
    estimate_from_window,
    push_to_window,
    window_from_vector,
    window_to_vector,
    window_vector_size,
)

SAMPLE_PERIOD_S = 0.02
NOISE_SIGMA_M = 0.005
NUM_READINGS = 10_000


def _student_t3_cdf(x: float) -> float:
    """Closed-form CDF of Student's t with 3 degrees of freedom."""
    return (
        0.5 + (x / (math.sqrt(3.0) * (1.0 + x * x / 3.0)) + math.atan(x / math.sqrt(3.0))) / math.pi
    )


def _run_stream(distance_fn, rate_fn, params, seed):
    """Feeds NUM_READINGS noisy samples through the shared pure code path.

    Returns:
        (estimates, true distance at the newest sample, true closing speed at
        the window's mean sample time) as numpy arrays, one row per sample.
    """
    rng = np.random.default_rng(seed)
    times_s = np.arange(NUM_READINGS) * SAMPLE_PERIOD_S
    readings_m = distance_fn(times_s) + rng.normal(0.0, NOISE_SIGMA_M, NUM_READINGS)
    window = empty_window(params.window_size)
    estimates = []
    mean_time_s = []
    for time_s, reading_m in zip(times_s.tolist(), readings_m.tolist(), strict=True):
        window = push_to_window(*window, time_s, reading_m, params)
        estimates.append(estimate_from_window(*window, params))
        times, _, count = window
        mean_time_s.append(sum(times[-count:]) / count)
    estimates = np.array(estimates)
    closing_speed_true = -rate_fn(np.array(mean_time_s))
    return estimates, distance_fn(times_s), closing_speed_true


SIGNALS = {
    "static": (lambda t: np.full_like(t, 1.0), lambda t: np.zeros_like(t)),
    # 0.5 m/s approach from 101 m to 1 m (ranges stay positive: the estimator
    # clips negative readings to 0, issue 8).
    "ramp": (lambda t: 101.0 - 0.5 * t, lambda t: np.full_like(t, -0.5)),
    "sinusoid": (
        lambda t: 1.0 + 0.3 * np.sin(2.0 * t),
        lambda t: 0.6 * np.cos(2.0 * t),
    ),
}

# Standard deviation of the line-fit slope for 5 equally spaced samples:
# sigma / sqrt(S_tt) with S_tt = T_s^2 * sum((i - 2)^2) = 10 T_s^2.
SLOPE_SIGMA_M_PER_S = NOISE_SIGMA_M / (SAMPLE_PERIOD_S * math.sqrt(10.0))


@pytest.mark.parametrize("signal", sorted(SIGNALS))
def test_line_fit_three_sigma_bound_and_unbiased_speed(signal):
    distance_fn, rate_fn = SIGNALS[signal]
    params = EstimatorParams(perception_range_m=200.0)
    estimates, true_m, closing_true = _run_stream(distance_fn, rate_fn, params, seed=11)
    fraction_below = float(np.mean(estimates[:, 0] <= true_m))
    print(f"{signal}: fraction d_S <= true distance = {fraction_below:.5f}")
    # Eq. (11) promises 99.7 % (3 sigma); with the noise floor the theory
    # gives 1 - 5e-5 for a straight line (measured: 1.0 on every signal).
    assert fraction_below >= 0.997

    full = estimates[:, 3] == params.window_size
    speed_error = estimates[full, 1] - closing_true[full]
    mean_error = float(np.mean(speed_error))
    rms_error = float(np.sqrt(np.mean(speed_error**2)))
    print(f"{signal}: closing speed mean error {mean_error:.2e} m/s, rms {rms_error:.4f} m/s")
    # Overlapping windows make the noise telescope out of the mean slope (the
    # slope weights of one sample sum to zero), leaving only end effects of
    # ~1e-4 m/s; the sinusoid adds a cubic-term bias of <2e-3 m/s amplitude
    # that averages out over its ~64 periods. 3e-3 m/s is ~4 % of the single
    # estimate's sigma (0.079 m/s).
    assert abs(mean_error) < 3e-3
    # The spread must match the least-squares theory: a 5 % band is ~5
    # standard errors of an rms estimated from 10,000 correlated samples.
    assert rms_error == pytest.approx(SLOPE_SIGMA_M_PER_S, rel=0.05)


def test_residual_sigma_alone_misses_the_paper_confidence():
    """Documents why the noise floor (DEVIATION) is needed."""
    params = EstimatorParams(noise_sigma_floor_m=0.0)
    distance_fn, rate_fn = SIGNALS["static"]
    estimates, true_m, _ = _run_stream(distance_fn, rate_fn, params, seed=12)
    fraction_below = float(np.mean(estimates[:, 0] <= true_m))
    # (line value - truth) / sigma_hat ~ sqrt(0.6) t_3 for 5 samples.
    theory = _student_t3_cdf(3.0 / math.sqrt(0.6))
    print(f"no floor: fraction {fraction_below:.5f}, theory {theory:.5f}")
    # Binomial standard error sqrt(0.015 * 0.985 / 1e4) = 0.0012, inflated by
    # window overlap; +-0.007 is several standard errors.
    assert fraction_below == pytest.approx(theory, abs=0.007)
    assert fraction_below < 0.997


def test_sample_and_hold_changes_only_at_sample_ticks():
    control_period_s = 0.001
    ticks_per_sample = 20  # T_s = 20 ms at T_R = 1 ms.
    estimator = RangeEstimator(EstimatorParams(sample_period_s=SAMPLE_PERIOD_S))
    rng = np.random.default_rng(3)
    previous = None
    change_ticks = []
    sample_ticks = []
    for tick in range(2000):
        time_s = tick * control_period_s
        if tick % ticks_per_sample == 0:
            sample_ticks.append(tick)
            reading_m = 1.0 - 0.3 * time_s + rng.normal(0.0, NOISE_SIGMA_M)
            assert estimator.push(time_s, reading_m)
        estimate = estimator.estimate(time_s)
        assert estimate.num_samples > 0  # never stale in this loop
        if estimate != previous:
            change_ticks.append(tick)
        previous = estimate
    assert set(change_ticks) <= set(sample_ticks)
    # Noisy readings change the estimate at (almost) every sample.
    assert len(change_ticks) >= len(sample_ticks) - 1


def test_flat_vector_path_equals_stateful_estimator():
    """A Drake-style flat state vector and RangeEstimator share one code path."""
    params = EstimatorParams()
    estimator = RangeEstimator(params)
    vector = window_to_vector(*empty_window(params.window_size))
    assert len(vector) == window_vector_size(params.window_size)
    rng = np.random.default_rng(5)
    for k in range(40):
        time_s = k * params.sample_period_s
        reading_m = float("nan") if k % 7 == 3 else 1.2 - 0.4 * time_s + rng.normal(0, 0.005)
        estimator.push(time_s, reading_m)
        window = window_from_vector(np.array(vector), params.window_size)
        vector = window_to_vector(*push_to_window(*window, time_s, reading_m, params))
        window = window_from_vector(np.array(vector), params.window_size)
        assert estimate_at_time(*window, time_s, params) == estimator.estimate(time_s)
        assert window == estimator.window


@pytest.mark.parametrize("mode", ["line_fit", "mean"])
def test_invalid_and_non_finite_samples_are_ignored(mode):
    params = EstimatorParams(mode=mode)
    estimator = RangeEstimator(params)
    for k in range(3):
        assert estimator.push(k * 0.02, 1.0 + 0.001 * k)
    before = estimator.window
    assert not estimator.push(0.06, float("nan"))
    assert not estimator.push(0.06, 0.5, valid=False)
    assert not estimator.push(float("nan"), 0.5)
    assert not estimator.push(0.04, 0.5)  # not newer than the newest sample
    assert not estimator.push(0.03, 0.5)  # out of order
    assert estimator.window == before
    estimate = estimator.estimate(0.06)
    assert estimate.num_samples == 3
    assert all(math.isfinite(value) for value in estimate)


def test_missing_samples_hold_then_stale_data_fails_safe():
    params = EstimatorParams()  # max_sample_age_s = 3 T_s = 60 ms
    assert params.max_sample_age_s == pytest.approx(0.06)
    estimator = RangeEstimator(params)
    for k in range(5):
        estimator.push(k * 0.02, 1.0)
    newest_s = 0.08
    held = estimator.estimate(newest_s)
    assert held.num_samples == 5
    assert held.distance_m == pytest.approx(1.0 - 3 * 0.005)
    # Two and three missing samples: still the held estimate.
    assert estimator.estimate(newest_s + 0.04) == held
    assert estimator.estimate(newest_s + 0.06) == held
    stale = estimator.estimate(newest_s + 0.061)
    assert stale == FAIL_SAFE_ESTIMATE
    assert stale.distance_m == 0.0 and stale.num_samples == 0
    assert estimator.estimate(float("nan")) == FAIL_SAFE_ESTIMATE


def test_held_estimate_ignores_staleness_and_keeps_the_sample_time():
    estimator = RangeEstimator()
    assert estimator.held_estimate() == (FAIL_SAFE_ESTIMATE, -math.inf)
    for k in range(5):
        estimator.push(k * 0.02, 1.0)
    held, newest_s = estimator.held_estimate()
    assert newest_s == 0.08
    assert held == estimator.estimate(0.08)
    assert estimator.estimate(10.0) == FAIL_SAFE_ESTIMATE  # stale by then
    assert estimator.held_estimate() == (held, newest_s)


@pytest.mark.parametrize("speed", [-0.1, math.nan, math.inf])
def test_unseen_human_speed_is_validated(speed):
    with pytest.raises(ValueError, match="unseen_human_speed_m_per_s"):
        EstimatorParams(unseen_human_speed_m_per_s=speed)


def test_empty_and_reset_give_fail_safe():
    estimator = RangeEstimator()
    assert estimator.estimate(0.0) == FAIL_SAFE_ESTIMATE
    estimator.push(0.0, 1.0)
    assert estimator.estimate(0.0).num_samples == 1
    estimator.reset()
    assert estimator.estimate(0.0) == FAIL_SAFE_ESTIMATE


def test_gap_longer_than_max_age_restarts_the_window():
    params = EstimatorParams()
    estimator = RangeEstimator(params)
    for k in range(5):
        estimator.push(k * 0.02, 1.0 - 0.01 * k)
    assert estimator.push(0.08 + 0.02 * 3, 0.9)  # gap 60 ms: kept
    assert estimator.window[2] == 5
    assert estimator.push(0.14 + 0.061, 0.5)  # gap 61 ms: restart
    assert estimator.window[2] == 1
    estimate = estimator.estimate(0.201)
    assert estimate.num_samples == 1
    assert estimate.closing_speed_m_per_s == 0.0


def test_infinite_readings_follow_the_range_sensor_convention():
    params = EstimatorParams()
    estimator = RangeEstimator(params)
    for k in range(5):
        assert estimator.push(k * 0.02, math.inf)  # no return: nothing in range
    far = estimator.estimate(0.08)
    assert far.num_samples == 5
    assert math.isfinite(far.distance_m)
    assert far.distance_m > params.perception_range_m  # not perceived (Remark 4)
    # Equal readings: the slope is zero up to the rounding of the window mean.
    assert far.closing_speed_m_per_s == pytest.approx(0.0, abs=1e-12)
    # A finite reading beyond the range is capped as well.
    estimator.push(0.10, 7.0)
    assert estimator.window[1][-1] == params.range_cap_m
    assert estimator.push(0.12, -math.inf)  # too close to measure: adjacent
    assert estimator.window[1][-1] == 0.0
    assert estimator.estimate(0.12).distance_m < 0.5


def test_non_finite_window_gives_fail_safe_estimate():
    params = EstimatorParams()
    times = (0.0, 0.02, 0.04, 0.06, 0.08)
    ranges = (1.0, 1.0, float("nan"), 1.0, 1.0)
    assert estimate_from_window(times, ranges, 5, params) == FAIL_SAFE_ESTIMATE
    assert estimate_from_window(times, (1.0,) * 4 + (math.inf,), 1, params) == FAIL_SAFE_ESTIMATE


def test_one_and_two_samples():
    params = EstimatorParams()
    one = estimate_from_window((0.0, 0.5), (0.0, 0.8), 1, params)
    assert one == RangeEstimate(0.8 - 3 * 0.005, 0.0, 0.005, 1)
    two = estimate_from_window((0.0, 0.02), (0.80, 0.79), 2, params)
    assert two.num_samples == 2
    assert two.closing_speed_m_per_s == pytest.approx(0.5)
    # The line through two points passes through the newest one; sigma = floor.
    assert two.distance_m == pytest.approx(0.79 - 3 * 0.005)
    assert two.sigma_m == 0.005
    with pytest.raises(ValueError, match="count"):
        estimate_from_window((0.0, 0.02), (0.8, 0.79), 3, params)


@pytest.mark.parametrize("speed_m_per_s", [0.5, -0.5])
def test_mean_mode_is_more_conservative_on_a_moving_target(speed_m_per_s):
    """Noise-free ramp: exact values of both modes (documented direction)."""
    line = EstimatorParams(mode="line_fit")
    mean = EstimatorParams(mode="mean")
    h = SAMPLE_PERIOD_S
    times = tuple(k * h for k in range(5))
    ranges = tuple(1.0 - speed_m_per_s * t for t in times)
    truth_m = ranges[-1]
    line_estimate = estimate_from_window(times, ranges, 5, line)
    mean_estimate = estimate_from_window(times, ranges, 5, mean)
    assert line_estimate.distance_m == pytest.approx(truth_m - 3 * 0.005, abs=1e-12)
    # Mean = value at the window centre (2 h earlier); the std of the trend is
    # |v| h sqrt(2.5) for 5 samples (ddof = 1).
    trend_std_m = abs(speed_m_per_s) * h * math.sqrt(2.5)
    expected_m = truth_m + speed_m_per_s * 2 * h - 3 * trend_std_m
    assert mean_estimate.distance_m == pytest.approx(expected_m, abs=1e-12)
    assert mean_estimate.sigma_m == pytest.approx(trend_std_m, rel=1e-12)
    assert mean_estimate.distance_m < line_estimate.distance_m
    assert mean_estimate.closing_speed_m_per_s == pytest.approx(speed_m_per_s)
    assert line_estimate.closing_speed_m_per_s == pytest.approx(speed_m_per_s)


def test_mean_mode_lower_on_noisy_ramp_and_jumps_when_motion_stops():
    line = EstimatorParams(mode="line_fit")
    mean = EstimatorParams(mode="mean")
    rng = np.random.default_rng(8)
    # 1.0 m down to 0.12 m (negative ranges would be clipped to 0).
    times = np.arange(89) * SAMPLE_PERIOD_S
    readings = 1.0 - 0.5 * times + rng.normal(0.0, NOISE_SIGMA_M, times.size)
    window = empty_window(5)
    differences = []
    for time_s, reading_m in zip(times.tolist(), readings.tolist(), strict=True):
        window = push_to_window(*window, time_s, reading_m, line)
        if window[2] == 5:
            differences.append(
                estimate_from_window(*window, line).distance_m
                - estimate_from_window(*window, mean).distance_m
            )
    # Noise-free difference is 3 |v| h sqrt(2.5) - 2 |v| h - 3 sigma_floor
    # = 0.0124 m; noise spreads it by a few mm.
    assert np.mean(differences) == pytest.approx(0.0124, abs=0.003)
    assert np.mean(np.array(differences) > 0.0) > 0.9

    # Approach at 0.5 m/s, then stop at 0.9 m: the literal mode's estimate
    # rises while the true distance is constant (the FSM chatter risk).
    ranges = [1.0 - 0.01 * k for k in range(10)] + [0.91] * 10
    window = empty_window(5)
    mean_estimates = []
    for k, range_m in enumerate(ranges):
        window = push_to_window(*window, k * SAMPLE_PERIOD_S, range_m, mean)
        estimate = estimate_from_window(*window, mean)
        assert estimate.distance_m <= range_m + 1e-12
        mean_estimates.append(estimate.distance_m)
    rise_m = mean_estimates[-1] - mean_estimates[9]
    assert rise_m > 0.01


def test_window_vector_round_trip_and_validation():
    window = ((0.0, 0.0, 0.1, 0.2, 0.3), (0.0, 0.0, 1.0, 0.9, 0.8), 3)
    vector = window_to_vector(*window)
    assert window_from_vector(vector, 5) == window
    with pytest.raises(ValueError, match="len"):
        window_from_vector(vector, 4)
    with pytest.raises(ValueError, match="window_size"):
        push_to_window((0.0,) * 4, (0.0,) * 4, 0, 0.0, 1.0, EstimatorParams())


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("sample_period_s", 0.0),
        ("sample_period_s", -0.02),
        ("sample_period_s", float("nan")),
        ("window_size", 1),
        ("window_size", 2.5),
        ("noise_sigma_floor_m", -0.001),
        ("noise_sigma_floor_m", math.inf),
        ("perception_range_m", 0.0),
        ("mode", "median"),
        ("max_sample_age_s", 0.0),
        ("max_sample_age_s", 0.01),  # below T_s = 0.02
    ],
)
def test_bad_parameters_raise_naming_them(name, value):
    with pytest.raises(ValueError, match=name):
        EstimatorParams(**{name: value})


def test_defaults():
    params = EstimatorParams()
    assert params.sample_period_s == 0.02
    assert params.window_size == 5
    assert params.max_sample_age_s == pytest.approx(0.06)
    assert EstimatorParams(sample_period_s=0.01).max_sample_age_s == pytest.approx(0.03)


def test_negative_ranges_are_clipped_to_zero():
    """Issue 8: one valid sample of -1e30 m after four of 1 m gave 7e17 m."""
    params = EstimatorParams()
    window = empty_window(params.window_size)
    for k in range(4):
        window = push_to_window(*window, 0.02 * k, 1.0, params)
    window = push_to_window(*window, 0.08, -1e30, params)
    assert window[1][-1] == 0.0
    estimate = estimate_from_window(*window, params)
    # A line through (1, 1, 1, 1, 0) is 0.4 m at the newest sample, minus
    # 3 sigma of its residuals: below every reading but the last.
    assert estimate.num_samples == 5
    assert -1.0 < estimate.distance_m < 0.4
    assert estimate.closing_speed_m_per_s > 0.0


@pytest.mark.parametrize("glitch_m", [-1e30, -1e308, -5e-324, -math.inf, 1e308])
def test_two_point_fit_is_exact_at_the_newest_sample(glitch_m):
    """The 2-point line cannot cancel: its value now is the newest (clipped) range."""
    params = EstimatorParams()
    window = empty_window(params.window_size)
    window = push_to_window(*window, 0.0, 1.0, params)
    window = push_to_window(*window, 0.02, glitch_m, params)
    estimate = estimate_from_window(*window, params)
    newest_m = min(max(glitch_m, 0.0), params.range_cap_m)
    assert estimate.distance_m == newest_m - 3.0 * params.noise_sigma_floor_m
    assert math.isfinite(estimate.closing_speed_m_per_s)


def test_raw_window_with_out_of_range_values_is_clipped_like_a_push():
    """A window from outside (a state vector) gets the same clipping."""
    params = EstimatorParams()
    times = (0.0, 0.02, 0.04, 0.06, 0.08)
    clipped = estimate_from_window(times, (1.0, 1.0, 1.0, 1.0, 0.0), 5, params)
    raw = estimate_from_window(times, (1.0, 1.0, 1.0, 1.0, -1e300), 5, params)
    assert raw == clipped
    far = estimate_from_window(times, (1e300,) * 5, 5, params)
    assert far.distance_m > params.perception_range_m  # not perceived
    assert far.distance_m < 2.0 * params.range_cap_m
