"""Tests of the robot safety bubble d_R (Section III.B, eqs. (8)-(9), Fig. 4).

Ruckig's velocity-control interface (target v = 0, a = 0, no position target)
is the oracle for the continuous-time stop.
"""

import dataclasses
import math

import hypothesis
import hypothesis.strategies as st
import numpy as np
import pytest
from numpy.testing import assert_allclose
from ruckig import ControlInterface, InputParameter, Result, Ruckig, Trajectory

from msea_drake.core.braking import (
    MAX_BRAKING_DISTANCE_M,
    BrakingLimits,
    BrakingProfile,
    braking_distance_m,
    braking_time_s,
    plan_stop,
)

PAPER_LIMITS = BrakingLimits(
    max_acceleration_m_per_s2=100.0, max_jerk_m_per_s3=1000.0, control_period_s=0.0
)
CONTROL_PERIODS_S = (1e-3, 4e-3, 1.7e-2)

# The oracle tolerances of the brief: 1e-9 m and 1e-9 s absolute. Random limits
# with j_m = 10 m/s^3 and a0 ~ 500 m/s^2 give excursions of ~1e6 m, whose ulp
# (~1e-10 m) makes a few-ulp disagreement approach 1e-9 m; rtol = 1e-12 covers
# that round-off without loosening the small-distance checks.
DISTANCE_ATOL_M = 1e-9
DISTANCE_RTOL = 1e-12
DURATION_ATOL_S = 1e-9


def _ruckig_stop(v0: float, a0: float, a_m: float, j_m: float) -> tuple[float, float, Trajectory]:
    """(duration, forward travel, trajectory) of Ruckig's velocity-interface stop."""
    inp = InputParameter(1)
    inp.control_interface = ControlInterface.Velocity
    inp.current_position = [0.0]
    inp.current_velocity = [v0]
    inp.current_acceleration = [a0]
    inp.target_velocity = [0.0]
    inp.target_acceleration = [0.0]
    inp.max_velocity = [1e9]  # Effectively unlimited: only a_m, j_m bind.
    inp.max_acceleration = [a_m]
    inp.max_jerk = [j_m]
    trajectory = Trajectory(1)
    # Offline calculate() of ruckig 0.19.4 reports Working, not Finished.
    result = Ruckig(1).calculate(inp, trajectory)
    assert result in (Result.Working, Result.Finished), result
    forward_travel = max(0.0, trajectory.position_extrema[0].max - 0.0)
    return trajectory.duration, forward_travel, trajectory


def _oracle_cases(
    acceleration_span: float = 1.0,
) -> list[tuple[float, float, float, float]]:
    """(v0, a0, a_m, j_m): the 25 x 21 paper grid plus 250 random limit sets.

    ``acceleration_span`` widens a0 to [-span a_m, span a_m].
    """
    cases = [
        (v0, a0, 100.0, 1000.0)
        for v0 in np.linspace(-2.0, 4.0, 25)
        for a0 in np.linspace(-100.0, 100.0, 21) * acceleration_span
    ]
    rng = np.random.default_rng(20240607)
    for _ in range(250):
        a_m = rng.uniform(1.0, 500.0)
        j_m = 10.0 ** rng.uniform(1.0, 5.0)
        v0 = rng.uniform(-5.0, 5.0)
        a0 = rng.uniform(-a_m, a_m) * acceleration_span
        cases.append((v0, a0, a_m, j_m))
    return [tuple(float(x) for x in case) for case in cases]


ORACLE_CASES = _oracle_cases()


def test_continuous_stop_matches_ruckig():
    expected_travel, expected_duration = [], []
    profile_travel, profile_duration, fast_travel, fast_duration = [], [], [], []
    for v0, a0, a_m, j_m in ORACLE_CASES:
        limits = BrakingLimits(a_m, j_m, 0.0)
        duration, travel, _ = _ruckig_stop(v0, a0, a_m, j_m)
        expected_travel.append(travel)
        expected_duration.append(duration)
        profile = plan_stop(v0, a0, limits)
        profile_travel.append(profile.forward_travel_m)
        profile_duration.append(profile.duration_s)
        fast_travel.append(braking_distance_m(v0, a0, limits))
        fast_duration.append(braking_time_s(v0, a0, limits))
    for travel in (profile_travel, fast_travel):
        assert_allclose(travel, expected_travel, rtol=DISTANCE_RTOL, atol=DISTANCE_ATOL_M)
    for duration in (profile_duration, fast_duration):
        assert_allclose(duration, expected_duration, rtol=0.0, atol=DURATION_ATOL_S)
    # The cases must exercise the undershoot (sup != final displacement) and
    # the plateau (Fig. 4 (b)) cases, or the comparison proves little. (The
    # paper grid alone has no plateau: that needs v0 > 5 m/s there.)
    profiles = [
        plan_stop(v0, a0, BrakingLimits(a_m, j_m, 0.0)) for v0, a0, a_m, j_m in ORACLE_CASES
    ]
    assert sum(p.forward_travel_m > p.final_displacement_m + 1e-6 for p in profiles) > 20
    assert sum(p.phase_durations_s[1] > 0.0 for p in profiles) > 20


def test_profile_states_match_ruckig_trajectory():
    # Same trajectory, not only the same summary numbers. 1e-9 as above.
    for v0, a0, a_m, j_m in ORACLE_CASES[::37]:
        profile = plan_stop(v0, a0, BrakingLimits(a_m, j_m, 0.0))
        _, _, trajectory = _ruckig_stop(v0, a0, a_m, j_m)
        for t in np.linspace(0.0, profile.duration_s, 7):
            expected = [values[0] for values in trajectory.at_time(float(t))]
            assert_allclose(profile.sample(float(t)), expected, rtol=1e-9, atol=1e-9)


def test_acceleration_beyond_limit_brake_matches_ruckig():
    # Default policy "brake": Ruckig ramps |a0| > a_m back into the limit with
    # full jerk first; d_R must still equal Ruckig's.
    expected, fast, profile_travel, durations, fast_durations = [], [], [], [], []
    expected_durations = []
    for v0, a0, a_m, j_m in _oracle_cases(acceleration_span=3.0):
        limits = BrakingLimits(a_m, j_m, 0.0)
        duration, travel, _ = _ruckig_stop(v0, a0, a_m, j_m)
        expected.append(travel)
        expected_durations.append(duration)
        fast.append(braking_distance_m(v0, a0, limits))
        fast_durations.append(braking_time_s(v0, a0, limits))
        profile = plan_stop(v0, a0, limits)
        profile_travel.append(profile.forward_travel_m)
        durations.append(profile.duration_s)
    for travel in (fast, profile_travel):
        assert_allclose(travel, expected, rtol=DISTANCE_RTOL, atol=DISTANCE_ATOL_M)
    for duration in (fast_durations, durations):
        assert_allclose(duration, expected_durations, rtol=0.0, atol=DURATION_ATOL_S)


def test_clip_policy_and_its_safety_direction():
    clip = dataclasses.replace(PAPER_LIMITS, acceleration_beyond_limit="clip")
    # "clip" plans from the clipped acceleration.
    assert braking_distance_m(0.5, 170.0, clip) == braking_distance_m(0.5, 100.0, clip)
    assert plan_stop(0.5, -170.0, clip).initial_acceleration_m_per_s2 == -100.0
    # Documented example: clipping a0 = 1.5 a_m hides most of the bubble.
    assert braking_distance_m(0.0, 150.0, PAPER_LIMITS) == pytest.approx(2.3203125, rel=1e-12)
    assert braking_distance_m(0.0, 150.0, clip) < 0.7
    # Over a grid: "brake" >= "clip" above +a_m, "clip" >= "brake" below -a_m
    # (1e-12 relative absorbs round-off only).
    for v0 in np.linspace(-3.0, 3.0, 13):
        for a0 in np.linspace(101.0, 400.0, 9):
            brake_high = braking_distance_m(v0, a0, PAPER_LIMITS)
            clip_high = braking_distance_m(v0, a0, clip)
            assert brake_high >= clip_high * (1.0 - 1e-12)
            brake_low = braking_distance_m(v0, -a0, PAPER_LIMITS)
            clip_low = braking_distance_m(v0, -a0, clip)
            assert clip_low >= brake_low * (1.0 - 1e-12)


@pytest.mark.parametrize("control_period_s", CONTROL_PERIODS_S)
def test_sampling_never_shrinks_bubble_and_adds_at_most_one_period(
    control_period_s,
):
    for v0, a0, a_m, j_m in ORACLE_CASES:
        continuous = BrakingLimits(a_m, j_m, 0.0)
        sampled = BrakingLimits(a_m, j_m, control_period_s)
        d_continuous = braking_distance_m(v0, a0, continuous)
        d_sampled = braking_distance_m(v0, a0, sampled)
        peak_speed = plan_stop(v0, a0, continuous).peak_speed_m_per_s
        # Exactly >=: d_sampled = d_continuous * scale with scale >= 1.
        assert d_sampled >= d_continuous
        # (scale - 1) d <= T_R d / t_b <= T_R v_peak; 1e-12 m plus 1e-15
        # relative is round-off room (the relative part for km distances).
        assert d_sampled <= (
            d_continuous + peak_speed * control_period_s + 1e-12 + 1e-15 * d_continuous
        )
        # The stop ends on a control period (eq. (9)); 1e-9 relative leaves
        # room for the product n_b * T_R and t_b * scale roundings.
        for duration in (
            braking_time_s(v0, a0, sampled),
            plan_stop(v0, a0, sampled).duration_s,
        ):
            periods = duration / control_period_s
            assert abs(periods - round(periods)) <= 1e-9 * max(periods, 1.0)
            assert duration >= braking_time_s(v0, a0, continuous) * (1.0 - 1e-12)
        # Fast path and profile agree (both are d_continuous * scale).
        assert braking_distance_m(v0, a0, sampled) == pytest.approx(
            plan_stop(v0, a0, sampled).forward_travel_m, rel=1e-12, abs=1e-15
        )


def test_ceil_ignores_float_noise_on_whole_periods():
    # a0 = 0, no plateau: t_b = 2 sqrt(v0 / j_m). Pick v0 so that t_b is a
    # whole number of periods; 0.3 / 0.1 = 2.9999999999999996 and
    # 3 * 0.1 = 0.30000000000000004 are the classic noise traps.
    limits = BrakingLimits(1e6, 1000.0, 0.1)
    for periods in (3, 7, 10):
        t_b = periods * 0.1
        v0 = 1000.0 * (t_b / 2.0) ** 2
        for relative_noise in (-1e-14, 0.0, 1e-14):
            v_noisy = v0 * (1.0 + relative_noise)
            continuous = braking_time_s(
                v_noisy, 0.0, dataclasses.replace(limits, control_period_s=0.0)
            )
            assert continuous == pytest.approx(t_b, rel=1e-13)
            assert braking_time_s(v_noisy, 0.0, limits) == pytest.approx(periods * 0.1, rel=1e-15)
            assert plan_stop(v_noisy, 0.0, limits).duration_s == pytest.approx(
                periods * 0.1, rel=1e-12
            )
        # A real excess (1e-6 relative in t_b) costs one more period.
        assert braking_time_s(v0 * (1.0 + 2e-6), 0.0, limits) == pytest.approx(
            (periods + 1) * 0.1, rel=1e-15
        )


def _sample_checks(profile: BrakingProfile, a_m: float, j_m: float) -> None:
    n = 20001
    times = np.linspace(0.0, profile.duration_s, n)
    position, velocity, acceleration = profile.sample(times)
    # Ends at rest. 1e-9 m/s and m/s^2 absolute as in the brief.
    end_position, end_velocity, end_acceleration = profile.sample(profile.duration_s)
    assert abs(end_velocity) <= 1e-9
    assert abs(end_acceleration) <= 1e-9
    assert end_position == pytest.approx(profile.final_displacement_m, abs=1e-12)
    # Held after the end.
    late = profile.sample(profile.duration_s + 1.0)
    assert late == pytest.approx((end_position, end_velocity, end_acceleration))
    # Trapezoidal integral of v reproduces x. The trapezoid rule errs by at
    # most T h^2 max|v''| / 12 = T h^2 j_m / 12; doubled, plus round-off.
    h = profile.duration_s / (n - 1)
    integrated = np.concatenate(([0.0], np.cumsum(0.5 * (velocity[1:] + velocity[:-1]) * h)))
    tolerance = 2.0 * profile.duration_s * h * h * j_m / 12.0 + 1e-12
    assert np.max(np.abs(integrated - position)) <= tolerance
    # Limits along the profile (1e-9 relative: round-off of a + j t).
    assert np.max(np.abs(acceleration)) <= a_m * (1.0 + 1e-9)
    if h > 0.0:
        jerk = np.diff(acceleration) / h
        assert np.max(np.abs(jerk)) <= j_m * (1.0 + 1e-6)
    # The sampled sup matches forward_travel_m to within one step of travel.
    sampled_travel = max(0.0, float(np.max(position)))
    assert sampled_travel <= profile.forward_travel_m + 1e-12
    assert sampled_travel >= profile.forward_travel_m - profile.peak_speed_m_per_s * h
    assert np.max(np.abs(velocity)) <= profile.peak_speed_m_per_s * (1.0 + 1e-12)


@pytest.mark.parametrize("control_period_s", (0.0, *CONTROL_PERIODS_S))
def test_sample_is_consistent_and_within_limits(control_period_s):
    for v0, a0, a_m, j_m in ORACLE_CASES[::11]:
        profile = plan_stop(v0, a0, BrakingLimits(a_m, j_m, control_period_s))
        _sample_checks(profile, a_m, j_m)


def test_sample_accepts_floats_and_arrays():
    profile = plan_stop(1.0, 20.0, PAPER_LIMITS)
    scalar = profile.sample(0.05)
    assert all(isinstance(value, float) for value in scalar)
    grid = np.linspace(0.0, profile.duration_s, 6).reshape(2, 3)
    position, velocity, acceleration = profile.sample(grid)
    assert position.shape == velocity.shape == acceleration.shape == (2, 3)
    assert velocity[1, 2] == pytest.approx(0.0, abs=1e-9)
    assert profile.sample(0.0) == (0.0, 1.0, 20.0)
    for bad in (-1e-3, math.nan, np.array([0.1, -0.1])):
        with pytest.raises(ValueError, match="t_s"):
            profile.sample(bad)


def test_time_scaled_keeps_velocity_shape():
    profile = plan_stop(0.8, -60.0, PAPER_LIMITS)
    scale = 2.5
    scaled = profile.time_scaled(scale)
    assert scaled.duration_s == pytest.approx(scale * profile.duration_s, rel=1e-14)
    assert scaled.forward_travel_m == pytest.approx(scale * profile.forward_travel_m, rel=1e-12)
    assert scaled.final_displacement_m == pytest.approx(
        scale * profile.final_displacement_m, rel=1e-12
    )
    assert scaled.peak_speed_m_per_s == pytest.approx(profile.peak_speed_m_per_s, rel=1e-12)
    times = np.linspace(0.0, scaled.duration_s, 50)
    x_new, v_new, a_new = scaled.sample(times)
    x_old, v_old, a_old = profile.sample(times / scale)
    assert_allclose(v_new, v_old, rtol=1e-12, atol=1e-12)
    assert_allclose(a_new, a_old / scale, rtol=1e-12, atol=1e-12)
    assert_allclose(x_new, x_old * scale, rtol=1e-12, atol=1e-12)
    assert profile.time_scaled(1.0) == profile
    for bad in (0.999, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="scale"):
            profile.time_scaled(bad)


def test_undershoot_excursion_differs_from_final_displacement():
    # v0 = 0.1 m/s while already decelerating at -a_m: the velocity must
    # undershoot below 0, the robot ends behind its sup. d_R is the sup.
    profile = plan_stop(0.1, -100.0, PAPER_LIMITS)
    assert profile.final_displacement_m < 0.0
    assert profile.forward_travel_m > 0.0
    _, travel, _ = _ruckig_stop(0.1, -100.0, 100.0, 1000.0)
    assert profile.forward_travel_m == pytest.approx(travel, abs=1e-12)


def test_moving_away_has_zero_bubble():
    # Remark 1: nothing ahead to stop for.
    for control_period_s in (0.0, 1e-3):
        limits = dataclasses.replace(PAPER_LIMITS, control_period_s=control_period_s)
        for v0 in np.linspace(-3.0, 0.0, 7):
            for a0 in np.linspace(-300.0, 0.0, 7):
                assert braking_distance_m(v0, a0, limits) == 0.0
                assert plan_stop(v0, a0, limits).forward_travel_m == 0.0
    # ... but moving away while accelerating forward is not "away".
    assert braking_distance_m(-0.1, 100.0, PAPER_LIMITS) > 0.0
    # The stop time is real even when moving away.
    assert braking_time_s(-1.0, 0.0, PAPER_LIMITS) > 0.0
    assert braking_distance_m(0.0, 0.0, PAPER_LIMITS) == 0.0
    assert braking_time_s(0.0, 0.0, PAPER_LIMITS) == 0.0


def test_from_force_limit_is_eq_8():
    limits = BrakingLimits.from_force_limit(
        mass_kg=2.0, max_force_N=100.0, max_jerk_m_per_s3=1000.0, control_period_s=1e-3
    )
    assert limits.max_acceleration_m_per_s2 == 50.0
    assert limits.max_jerk_m_per_s3 == 1000.0
    assert limits.control_period_s == 1e-3
    assert limits.acceleration_beyond_limit == "brake"


_BAD_POSITIVE = (0.0, -1.0, math.nan, math.inf, -math.inf)
_BAD_NON_NEGATIVE = (-1e-3, math.nan, math.inf)


@pytest.mark.parametrize(
    ("name", "bad_values"),
    [
        ("max_acceleration_m_per_s2", _BAD_POSITIVE),
        ("max_jerk_m_per_s3", _BAD_POSITIVE),
        ("control_period_s", _BAD_NON_NEGATIVE),
    ],
)
def test_limits_reject_bad_values(name, bad_values):
    good = {
        "max_acceleration_m_per_s2": 100.0,
        "max_jerk_m_per_s3": 1000.0,
        "control_period_s": 1e-3,
    }
    for bad in bad_values:
        with pytest.raises(ValueError, match=name):
            BrakingLimits(**{**good, name: bad})


@pytest.mark.parametrize(
    ("name", "bad_values"),
    [
        ("mass_kg", _BAD_POSITIVE),
        ("max_force_N", _BAD_POSITIVE),
        ("max_jerk_m_per_s3", _BAD_POSITIVE),
        ("control_period_s", _BAD_NON_NEGATIVE),
    ],
)
def test_from_force_limit_rejects_bad_values(name, bad_values):
    good = {
        "mass_kg": 1.0,
        "max_force_N": 100.0,
        "max_jerk_m_per_s3": 1000.0,
        "control_period_s": 1e-3,
    }
    for bad in bad_values:
        with pytest.raises(ValueError, match=name):
            BrakingLimits.from_force_limit(**{**good, name: bad})


def test_other_bad_values_are_rejected():
    with pytest.raises(ValueError, match="acceleration_beyond_limit"):
        BrakingLimits(100.0, 1000.0, 0.0, acceleration_beyond_limit="saturate")
    with pytest.raises(ValueError, match="phase_durations_s"):
        BrakingProfile(1.0, 0.0, (0.1, 0.2), (1.0,))
    with pytest.raises(ValueError, match=r"phase_durations_s\[0\]"):
        BrakingProfile(1.0, 0.0, (-0.1,), (1.0,))
    with pytest.raises(ValueError, match="initial_velocity_m_per_s"):
        BrakingProfile(math.nan, 0.0, (0.1,), (1.0,))
    with pytest.raises(ValueError, match="nan_speed_m_per_s"):
        braking_distance_m(math.nan, 0.0, PAPER_LIMITS, nan_speed_m_per_s=-1.0)


@pytest.mark.parametrize("control_period_s", (0.0, 1e-3, 1.7e-2))
def test_non_finite_inputs_give_a_finite_worst_case(control_period_s):
    limits = dataclasses.replace(PAPER_LIMITS, control_period_s=control_period_s)
    nan_speed = 10.0  # The documented default.
    # Comparison states: every |v0| <= nan_speed, |a0| <= a_m on a grid that
    # includes the corners (the suspected worst case (10, +a_m) among them).
    finite_states = [
        (v0, a0)
        for v0 in np.linspace(-nan_speed, nan_speed, 41)
        for a0 in np.linspace(-100.0, 100.0, 21)
    ]
    worst_distance = max(braking_distance_m(v, a, limits) for v, a in finite_states)
    worst_time = max(braking_time_s(v, a, limits) for v, a in finite_states)
    for v0, a0 in [
        (math.nan, 0.0),
        (0.0, math.nan),
        (math.inf, 0.0),
        (-math.inf, -1.0),
        (1.0, -math.inf),
        (math.nan, math.nan),
    ]:
        distance = braking_distance_m(v0, a0, limits)
        duration = braking_time_s(v0, a0, limits)
        assert math.isfinite(distance)
        assert math.isfinite(duration)
        assert distance >= worst_distance
        assert duration >= worst_time
        profile = plan_stop(v0, a0, limits)
        assert math.isfinite(profile.forward_travel_m)
        # The stop from the worst case (v_w, +a_m) (eq. (9) stretches it, so
        # its initial acceleration is a_m / scale).
        assert profile == plan_stop(nan_speed, 100.0, limits)
    # A known finite velocity above nan_speed is kept when only a0 is bad.
    assert braking_distance_m(20.0, math.nan, limits) >= braking_distance_m(20.0, 100.0, limits)
    assert braking_distance_m(math.nan, 0.0, limits, nan_speed_m_per_s=2.0) < (
        braking_distance_m(math.nan, 0.0, limits)
    )


def test_paper_scenario_bubble_is_plausible():
    # m_R = 1 kg, F_m = 100 N, j_m = 1000 m/s^3, T_R = 1 ms; x_V = 2 sin t peaks
    # at 2 m/s. Hand calculation: A = sqrt(j v0) = 44.7 < a_m, t_b = 2A/j =
    # 0.0894 s, d = v0 t_b - A^3 / j^2 ... = v0 t_b / 2 = 0.0894 m.
    limits = BrakingLimits.from_force_limit(1.0, 100.0, 1000.0, 1e-3)
    continuous = dataclasses.replace(limits, control_period_s=0.0)
    t_b = 2.0 * math.sqrt(2.0 / 1000.0)
    assert braking_time_s(2.0, 0.0, continuous) == pytest.approx(t_b, rel=1e-14)
    assert braking_distance_m(2.0, 0.0, continuous) == pytest.approx(2.0 * t_b / 2.0, rel=1e-14)
    assert braking_time_s(2.0, 0.0, limits) == pytest.approx(0.090, rel=1e-14)


_LIMIT_SETS = st.tuples(
    st.floats(1.0, 500.0),  # a_m, m/s^2
    st.floats(10.0, 1e5),  # j_m, m/s^3
)


@hypothesis.settings(max_examples=300, deadline=None, derandomize=True)
@hypothesis.given(
    limit_set=_LIMIT_SETS,
    v_low=st.floats(-5.0, 5.0),
    v_step=st.floats(0.0, 5.0),
    acceleration_fraction=st.floats(-1.0, 1.0),
)
def test_continuous_bubble_is_monotone_in_velocity(limit_set, v_low, v_step, acceleration_fraction):
    # Checked numerically before asserting: holds for every a0 in [-a_m, a_m]
    # in continuous time. (The sampled d_R is NOT monotone: the eq. (9)
    # stretch factor drops after each period boundary.)
    a_m, j_m = limit_set
    limits = BrakingLimits(a_m, j_m, 0.0)
    a0 = acceleration_fraction * a_m
    lower = braking_distance_m(v_low, a0, limits)
    higher = braking_distance_m(v_low + v_step, a0, limits)
    # 1e-12 relative: round-off of nearly equal inputs.
    assert higher >= lower * (1.0 - 1e-12) - 1e-15


@hypothesis.settings(max_examples=300, deadline=None, derandomize=True)
@hypothesis.given(
    limit_set=_LIMIT_SETS,
    v0=st.floats(-5.0, 5.0),
    a_low_fraction=st.floats(-3.0, 3.0),
    a_step_fraction=st.floats(0.0, 3.0),
)
def test_continuous_bubble_is_monotone_in_acceleration(
    limit_set, v0, a_low_fraction, a_step_fraction
):
    # Also beyond the limit with the default "brake" policy (checked first).
    a_m, j_m = limit_set
    limits = BrakingLimits(a_m, j_m, 0.0)
    lower = braking_distance_m(v0, a_low_fraction * a_m, limits)
    higher = braking_distance_m(v0, (a_low_fraction + a_step_fraction) * a_m, limits)
    assert higher >= lower * (1.0 - 1e-12) - 1e-15


@hypothesis.settings(max_examples=300, deadline=None, derandomize=True)
@hypothesis.given(
    limit_set=_LIMIT_SETS,
    v0=st.floats(-5.0, 5.0),
    acceleration_fraction=st.floats(-3.0, 3.0),
    control_period_s=st.floats(1e-4, 5e-2),
)
def test_fast_path_equals_profile_and_sampling_bound(
    limit_set, v0, acceleration_fraction, control_period_s
):
    a_m, j_m = limit_set
    a0 = acceleration_fraction * a_m
    sampled = BrakingLimits(a_m, j_m, control_period_s)
    continuous = BrakingLimits(a_m, j_m, 0.0)
    profile = plan_stop(v0, a0, sampled)
    d_sampled = braking_distance_m(v0, a0, sampled)
    assert d_sampled == pytest.approx(profile.forward_travel_m, rel=1e-9, abs=1e-12)
    d_continuous = braking_distance_m(v0, a0, continuous)
    assert d_continuous <= d_sampled
    assert d_sampled <= (
        d_continuous + profile.peak_speed_m_per_s * control_period_s + 1e-12 + 1e-15 * d_continuous
    )


def test_denormal_acceleration_does_not_overflow_the_sampling_stretch():
    """Regression: a0 ~ 1e-308 gave t_b ~ 1e-310 and an infinite eq. (9) factor."""
    limits = BrakingLimits(1.0, 80.0, 0.03125)
    distance = braking_distance_m(0.0, 1.374604420383069e-308, limits)
    assert math.isfinite(distance) and 0.0 <= distance < 1e-12
    assert plan_stop(0.0, 1.374604420383069e-308, limits).forward_travel_m < 1e-12


# Issue "Reliability and scale", item 1: extreme finite a_m (F_m,u / m_u along
# a contact axis) gave d_R = +inf (a_m = 5e-324) or NaN (a_m = 1e308 with
# a0 = 1e155), so that d of eq. (7) was -inf or NaN.
@pytest.mark.parametrize(
    "v0, a0, a_m",
    [
        (0.39, 0.0, 5e-324),  # stop ~ v0^2 / (2 a_m) = 1.5e322 m: beyond the cap
        (2.47, 1e155, 1e308),  # a0^3 / j_m^2 ~ 1e459 m: beyond the cap
        (1.0, 0.0, 1.7976931348623157e308),
    ],
)
def test_extreme_axis_acceleration_saturates_at_a_finite_cap(v0, a0, a_m):
    distance = braking_distance_m(v0, a0, PAPER_LIMITS, max_acceleration_m_per_s2=a_m)
    lower_m = min(v0 * v0 / (2.0 * a_m), MAX_BRAKING_DISTANCE_M)
    assert math.isfinite(distance) and lower_m <= distance <= MAX_BRAKING_DISTANCE_M
    assert braking_distance_m(v0, a0, BrakingLimits(a_m, 1000.0, 0.0)) == distance


def test_extreme_limits_keep_the_stop_exact():
    # The closed forms are invariant under a change of units; limits outside
    # the float path's window (here a_m ~ 1e-120 .. 1e240 m/s^2) are
    # evaluated exactly, not bounded: d_R scales with the length unit.
    reference = BrakingLimits(100.0, 1000.0, 1e-3)
    for time_exp, length_exp in [(300, 400), (-300, -400), (0, 500), (-100, -700)]:
        time_unit, length_unit = 2.0**time_exp, 2.0**length_exp
        acceleration_unit = length_unit / time_unit**2
        limits = BrakingLimits(
            100.0 * acceleration_unit, 1000.0 * length_unit / time_unit**3, 1e-3 * time_unit
        )
        assert not 2.0**-60 <= limits.max_acceleration_m_per_s2 <= 2.0**60
        for v0, a0 in [(2.0, 0.0), (0.39, 50.0), (1.0, -150.0), (-1.0, 80.0), (0.5, 250.0)]:
            scaled = braking_distance_m(
                v0 * length_unit / time_unit, a0 * acceleration_unit, limits
            )
            expected = braking_distance_m(v0, a0, reference) * length_unit
            assert scaled == pytest.approx(expected, rel=1e-12)
            assert braking_time_s(
                v0 * length_unit / time_unit, a0 * acceleration_unit, limits
            ) == pytest.approx(braking_time_s(v0, a0, reference) * time_unit, rel=1e-12)


def test_tiny_jerk_limit_keeps_the_forward_travel():
    # j_m = 5e-324: the acceleration a0 = -1 cannot change, so the robot
    # coasts to v = 0 over v0^2 / (2 |a0|) = 0.5 m (a change of units that
    # flushed v0 to 0 would give the smallest float instead).
    limits = BrakingLimits(1.0, 5e-324, 0.0)
    assert braking_distance_m(1.0, -1.0, limits) == pytest.approx(0.5, rel=1e-12)
