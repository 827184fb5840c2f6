"""Tests of the obstacle bubble, eq. (10) (msea_drake.core.bubble)."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from msea_drake.core.bubble import (
    ISO_TS_15066_BODY_REGIONS,
    ObstacleBubbleParams,
    nominal_obstacle_bubble_m,
    obstacle_bubble_m,
)

any_float = st.floats(allow_nan=True, allow_infinity=True)
speeds = st.floats(min_value=-100.0, max_value=100.0)
periods = st.floats(min_value=0.0, max_value=10.0)
angles = st.one_of(st.none(), any_float)


@st.composite
def bubble_params(draw):
    optional = st.one_of(st.none(), st.floats(min_value=0.0, max_value=1e6))
    return ObstacleBubbleParams(
        nominal_bubble_m=draw(st.floats(min_value=1e-4, max_value=1.0)),
        obstacle_mass_kg=draw(optional),
        obstacle_curvature_per_m=draw(optional),
        obstacle_stiffness_n_per_m=draw(optional),
        frontal_impact_gain=draw(st.floats(min_value=1.0, max_value=10.0)),
    )


def test_section_v_defaults():
    params = ObstacleBubbleParams()
    # K_v = 1 + 2/1 = 3, K_t = 1 + 0.02/0.1 = 1.2, every other K = 1.
    assert obstacle_bubble_m(2.0, 0.02, params) == pytest.approx(0.05 * 3.0 * 1.2, rel=1e-12)
    assert obstacle_bubble_m(0.0, 0.02, params) == pytest.approx(0.05 * 1.2, rel=1e-12)
    assert obstacle_bubble_m(0.0, 0.0, params) == pytest.approx(0.05, rel=1e-12)
    # Moving apart: K_v = 1.
    assert obstacle_bubble_m(-1.5, 0.02, params) == obstacle_bubble_m(0.0, 0.02, params)


def test_nominal_bubble_remark_4():
    params = ObstacleBubbleParams(nominal_bubble_m=0.07, frontal_impact_gain=3.0)
    assert nominal_obstacle_bubble_m(params) == 0.07


@given(speed=any_float, period=periods, angle=angles, params=bubble_params())
def test_bubble_is_finite_and_at_least_nominal(speed, period, angle, params):
    bubble_m = obstacle_bubble_m(speed, period, params, angle)
    assert math.isfinite(bubble_m)
    assert bubble_m >= params.nominal_bubble_m


@given(speeds, speeds, periods, angles, bubble_params())
def test_bubble_monotone_in_closing_speed(speed_a, speed_b, period, angle, params):
    low, high = sorted((speed_a, speed_b))
    assert obstacle_bubble_m(low, period, params, angle) <= obstacle_bubble_m(
        high, period, params, angle
    )


@given(speeds, periods, periods, angles, bubble_params())
def test_bubble_monotone_in_sample_period(speed, period_a, period_b, angle, params):
    low, high = sorted((period_a, period_b))
    assert obstacle_bubble_m(speed, low, params, angle) <= obstacle_bubble_m(
        speed, high, params, angle
    )


def test_meeting_angle_factor():
    params = ObstacleBubbleParams(frontal_impact_gain=2.5)
    assert params.meeting_angle_gain(math.pi) == pytest.approx(2.5)
    assert params.meeting_angle_gain(math.pi / 2) == pytest.approx(1.0)
    assert params.meeting_angle_gain(0.0) == 1.0  # diverging: never below 1
    assert params.meeting_angle_gain(0.75 * math.pi) == pytest.approx(1.0 + 1.5 * math.sqrt(0.5))
    shear_m = obstacle_bubble_m(1.0, 0.02, params, math.pi / 2)
    assert obstacle_bubble_m(1.0, 0.02, params, math.pi) == pytest.approx(2.5 * shear_m)
    # The default angle is frontal, the worst case; so is a NaN angle.
    assert obstacle_bubble_m(1.0, 0.02, params) == pytest.approx(2.5 * shear_m)
    assert obstacle_bubble_m(1.0, 0.02, params, float("nan")) == pytest.approx(2.5 * shear_m)


def test_non_finite_speed_uses_documented_worst_case():
    params = ObstacleBubbleParams()
    worst_m = 0.05 * (1.0 + 3.0) * 1.2  # unknown_closing_speed_m_per_s = 3
    for speed in (float("nan"), math.inf, -math.inf):
        assert obstacle_bubble_m(speed, 0.02, params) == pytest.approx(worst_m)


def test_obstacle_property_gains():
    params = ObstacleBubbleParams(
        obstacle_mass_kg=1.0,
        obstacle_curvature_per_m=100.0,
        obstacle_stiffness_n_per_m=1.0e5,
    )
    assert params.mass_gain() == pytest.approx(1.5)  # m_O = m_ref: mu / m_R = 1/2
    assert params.curvature_gain() == pytest.approx(2.0)
    assert params.stiffness_gain() == pytest.approx(math.sqrt(2.0))
    assert obstacle_bubble_m(0.0, 0.0, params) == pytest.approx(0.05 * 1.5 * 2.0 * math.sqrt(2.0))
    # Massless obstacle: K_m = 1; an immovable one stays below 2.
    assert ObstacleBubbleParams(obstacle_mass_kg=0.0).mass_gain() == 1.0
    assert 1.99 < ObstacleBubbleParams(obstacle_mass_kg=1e6).mass_gain() < 2.0
    defaults = ObstacleBubbleParams()
    assert defaults.mass_gain() == defaults.curvature_gain() == defaults.stiffness_gain() == 1.0


def test_iso_ts_15066_presets():
    hand = ObstacleBubbleParams.for_body_region("hand", frontal_impact_gain=2.0)
    assert hand.obstacle_stiffness_n_per_m == 75.0e3
    assert hand.obstacle_mass_kg == 0.6
    assert hand.frontal_impact_gain == 2.0
    assert hand.stiffness_gain() == pytest.approx(math.sqrt(1.75))
    for region in ISO_TS_15066_BODY_REGIONS:
        params = ObstacleBubbleParams.for_body_region(region)
        assert obstacle_bubble_m(1.0, 0.02, params) > obstacle_bubble_m(
            1.0, 0.02, ObstacleBubbleParams()
        )
    with pytest.raises(ValueError, match="region"):
        ObstacleBubbleParams.for_body_region("elbow_tip")


class _QuadraticSpeedBubble(ObstacleBubbleParams):
    def speed_gain(self, closing_speed_m_per_s):
        return 1.0 + max(closing_speed_m_per_s, 0.0) ** 2


class _BrokenGainBubble(ObstacleBubbleParams):
    def sample_period_gain(self, sample_period_s):
        return 0.5 if sample_period_s < 1.0 else float("nan")


def test_gains_can_be_overridden_and_are_checked():
    assert obstacle_bubble_m(2.0, 0.0, _QuadraticSpeedBubble()) == pytest.approx(0.05 * 5.0)
    broken = _BrokenGainBubble()
    assert obstacle_bubble_m(0.0, 0.5, broken) == 0.05  # a gain < 1 is raised to 1
    with pytest.raises(ValueError, match="sample_period_gain"):
        obstacle_bubble_m(0.0, 2.0, broken)


@pytest.mark.parametrize("period", [-0.01, float("nan"), math.inf])
def test_bad_sample_period_raises(period):
    with pytest.raises(ValueError, match="sample_period_s"):
        obstacle_bubble_m(1.0, period, ObstacleBubbleParams())


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("nominal_bubble_m", 0.0),
        ("nominal_bubble_m", float("nan")),
        ("speed_reference_m_per_s", -1.0),
        ("sample_period_reference_s", 0.0),
        ("obstacle_mass_kg", -1.0),
        ("mass_reference_kg", 0.0),
        ("obstacle_curvature_per_m", -0.1),
        ("curvature_reference_per_m", 0.0),
        ("obstacle_stiffness_n_per_m", math.inf),
        ("stiffness_reference_n_per_m", -5.0),
        ("frontal_impact_gain", 0.9),
        ("frontal_impact_gain", math.inf),
        ("default_meeting_angle_rad", float("nan")),
        ("unknown_closing_speed_m_per_s", -0.1),
    ],
)
def test_bad_parameters_raise_naming_them(name, value):
    with pytest.raises(ValueError, match=name):
        ObstacleBubbleParams(**{name: value})
