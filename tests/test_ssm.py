"""SSM: the allowed speed inverts S_p, and the governed robot stops before S_p."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from msea_drake.core.ssm import (
    SpeedSeparationGovernor,
    SsmParams,
    allowed_robot_speed_m_per_s,
    protective_distance_m,
)

PARAMS = SsmParams(
    reaction_time_s=0.1,
    deceleration_m_per_s2=5.0,
    intrusion_distance_m=0.05,
    sensor_uncertainty_m=0.015,
)


@given(
    separation_m=st.floats(0.0, 10.0),
    human_speed_m_per_s=st.floats(0.0, 2.5),
)
def test_allowed_speed_puts_the_protective_distance_exactly_at_the_separation(
    separation_m, human_speed_m_per_s
):
    speed = allowed_robot_speed_m_per_s(separation_m, human_speed_m_per_s, PARAMS)
    at_rest_m = protective_distance_m(0.0, human_speed_m_per_s, PARAMS)
    if separation_m <= at_rest_m:
        assert speed == 0.0
    else:
        assert speed > 0.0
        assert protective_distance_m(speed, human_speed_m_per_s, PARAMS) == pytest.approx(
            separation_m, rel=1e-9, abs=1e-12
        )


def test_faults_give_no_speed_or_the_worst_human_speed():
    assert allowed_robot_speed_m_per_s(math.nan, 1.0, PARAMS) == 0.0
    assert allowed_robot_speed_m_per_s(math.inf, 1.0, PARAMS) == 0.0
    worst = allowed_robot_speed_m_per_s(2.0, 2.0, PARAMS)
    assert allowed_robot_speed_m_per_s(2.0, math.nan, PARAMS) == worst
    assert allowed_robot_speed_m_per_s(100.0, 0.0, PARAMS) == PARAMS.max_speed_m_per_s


def test_bad_parameters_are_refused_by_name():
    with pytest.raises(ValueError, match="deceleration_m_per_s2"):
        SsmParams(deceleration_m_per_s2=0.0)
    with pytest.raises(ValueError, match="reaction_time_s"):
        SsmParams(reaction_time_s=-0.1)


def _protective_stop_min_gap_m(gap_m, robot_speed, human_speed, params):
    """Smallest gap while the robot reacts, then brakes at a, and the human walks on."""
    dt, t, speed, smallest = 1e-4, 0.0, robot_speed, gap_m
    while speed > 0.0:
        if t >= params.reaction_time_s:
            speed = max(speed - params.deceleration_m_per_s2 * dt, 0.0)
        gap_m -= (speed + human_speed) * dt
        smallest = min(smallest, gap_m)
        t += dt
    return smallest


def _approach(governed: bool, human_speed=1.6, reference_speed=1.5, duration_s=3.0):
    """A human walking at constant speed towards a robot whose x_V runs at it."""
    governor = SpeedSeparationGovernor(PARAMS)
    state = governor.initial_state(0.0)
    period = PARAMS.control_period_s
    history = []
    for tick in range(round(duration_s / period)):
        time_s = tick * period
        human_m = 5.0 - human_speed * time_s
        gap_m = human_m - state.position_m
        reference_m = reference_speed * time_s
        if governed:
            state = governor.step(state, reference_m, gap_m, human_speed)
        else:
            state = state._replace(
                speed_m_per_s=(reference_m - state.position_m) / period, position_m=reference_m
            )
        history.append((gap_m, state.speed_m_per_s))
    return history


def test_governed_robot_on_a_constant_speed_approach_stops_before_the_protective_distance():
    human_speed, period = 1.6, PARAMS.control_period_s
    history = _approach(governed=True, human_speed=human_speed)
    at_rest_m = protective_distance_m(0.0, human_speed, PARAMS)
    # The robot moved, then came to rest, and stays at rest once the human is
    # within S_p(0) (it keeps walking towards the robot).
    speeds = [speed for _, speed in history]
    assert max(speeds) > 1.0
    assert speeds[-1] == 0.0
    for gap_m, speed in history:
        # A moving robot respects S_p at the gap measured before the tick;
        # within S_p(0) it does not move.
        if speed > 0.0:
            assert protective_distance_m(speed, human_speed, PARAMS) <= gap_m * (1 + 1e-12)
        if gap_m <= at_rest_m:
            assert speed == 0.0
    # A protective stop started at any tick (react T_r, brake at a, human
    # walking on) ends before the intrusion and uncertainty margin C + Z.
    for gap_m, speed in history[::20]:
        next_gap_m = gap_m - (speed + human_speed) * period
        if speed > 0.0:
            smallest = _protective_stop_min_gap_m(next_gap_m, speed, human_speed, PARAMS)
            assert smallest >= PARAMS.margin_m - (speed + human_speed) * period - 1e-3


def test_without_the_governor_the_same_approach_violates_the_protective_distance():
    human_speed = 1.6
    history = _approach(governed=False, human_speed=human_speed)
    assert any(
        protective_distance_m(speed, human_speed, PARAMS) > gap_m for gap_m, speed in history
    )


def test_moving_away_is_not_limited_and_nan_reference_holds():
    governor = SpeedSeparationGovernor(PARAMS)
    state = governor.initial_state(1.0)
    away = governor.step(state, 0.999, 0.0, 1.6)  # human at contact, robot retreats
    assert away.allowed_speed_m_per_s == 0.0
    assert away.position_m == pytest.approx(0.999)
    held = governor.step(state, math.nan, 1.0, 1.6)
    assert held.position_m == 1.0 and held.speed_m_per_s == 0.0
    towards_minus = governor.step(state, 0.5, 0.0, 1.6, direction_to_human=-1.0)
    assert towards_minus.position_m == 1.0  # the human lies towards -x: approach blocked
