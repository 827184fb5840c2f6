"""SSM: the allowed speed inverts S_p, the governed robot and the SSM controller stop before S_p."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from msea_drake.core.controllers import (
    CONTROLLER_STATE_SIZE,
    NO_STAGE,
    ControllerInput,
    ControllerState,
)
from msea_drake.core.params import RobotLimits
from msea_drake.core.sinusoid import Sinusoid
from msea_drake.core.ssm import (
    SpeedSeparationGovernor,
    SsmController,
    SsmParams,
    SsmState,
    allowed_robot_speed_m_per_s,
    protective_distance_m,
)
from msea_drake.scenes.slider.diagram import build_slider_diagram, simulate
from msea_drake.scenes.slider.scenario import load_scenario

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


# ---------------------------------------------------------------- the controller

ROBOT = RobotLimits()


def _input(position=0.0, velocity=0.0, reference=0.0, separation=1.0, closing=None, time_s=0.0):
    return ControllerInput(
        time_s,
        position,
        velocity,
        reference,
        ROBOT.mass_kg,
        ROBOT.max_force_N,
        NO_STAGE,
        math.inf,
        separation,
        velocity if closing is None else closing,
    )


def test_controller_state_is_a_view_of_the_controller_state_layout():
    assert len(SsmState._fields) == CONTROLLER_STATE_SIZE
    shared = ControllerState._fields[:9] + ControllerState._fields[-1:]
    assert SsmState._fields[:9] + SsmState._fields[-1:] == shared
    controller = SsmController(ROBOT)
    assert isinstance(controller.initial_state(), ControllerState)
    assert controller.initial_state().stage == NO_STAGE


def test_far_from_the_obstacle_ssm_is_the_nominal_impedance():
    """With room to spare, x_G = x_V and F = k_0 e - b_0 v, IC's law."""
    params = SsmParams()
    controller = SsmController(ROBOT, params)
    state = controller.initial_state()
    state, _ = controller.step(state, _input(separation=1.5))
    inputs = _input(position=0.0, velocity=0.3, reference=0.001, separation=1.5, time_s=1e-3)
    state, out = controller.step(state, inputs)
    expected = params.stiffness_N_per_m * 0.001 - params.damping_N_s_per_m * 0.3
    assert out.force_N == pytest.approx(expected, rel=1e-12)
    assert SsmState._make(state).governed_position_m == pytest.approx(0.001)
    assert SsmState._make(state).protective_stop == 0.0


def test_within_the_protective_distance_the_reference_stops_and_the_robot_brakes_at_a():
    params = SsmParams(damping_N_s_per_m=0.0)  # so the stop, not b_0, brakes
    controller = SsmController(ROBOT, params)
    state, _ = controller.step(controller.initial_state(), _input(separation=1.5))
    # D below S_p(0) = v_h T_r + Z_d: no approach allowed. The robot moves
    # at 1 m/s towards the obstacle with x_V well ahead.
    inputs = _input(velocity=1.0, reference=0.5, separation=0.01, closing=1.0, time_s=1e-3)
    state, out = controller.step(state, inputs)
    view = SsmState._make(state)
    assert view.allowed_speed_m_per_s == 0.0
    assert view.governed_position_m == 0.0  # x_G did not move towards x_V
    assert view.protective_stop == 1.0
    assert out.force_N == pytest.approx(-ROBOT.mass_kg * params.deceleration_m_per_s2)
    # Moving away is not limited: x_V behind the robot pulls it back.
    state, out = controller.step(
        state, _input(velocity=-0.1, reference=-0.5, separation=0.01, time_s=2e-3)
    )
    assert out.force_N < 0.0 and SsmState._make(state).governed_position_m < 0.0


def test_human_speed_is_the_closing_speed_minus_the_robot_speed():
    params = SsmParams()
    controller = SsmController(ROBOT, params)
    state, _ = controller.step(controller.initial_state(), _input(separation=1.5))
    state, _ = controller.step(
        state, _input(velocity=0.4, reference=0.1, separation=0.8, closing=1.0, time_s=1e-3)
    )
    view = SsmState._make(state)
    assert view.human_speed_m_per_s == pytest.approx(0.6)
    assert view.allowed_speed_m_per_s == pytest.approx(
        allowed_robot_speed_m_per_s(0.8, 0.6, params)
    )
    assert view.protective_distance_m == pytest.approx(protective_distance_m(0.4, 0.6, params))


@pytest.mark.parametrize(
    "change",
    [
        dict(position=math.nan),
        dict(velocity=math.inf),
        dict(separation=math.nan),
        dict(separation=math.inf),
        dict(closing=math.nan),
        dict(reference=math.nan),
    ],
)
def test_faults_give_a_finite_force_on_the_safe_side(change):
    controller = SsmController(ROBOT)
    state, _ = controller.step(controller.initial_state(), _input(separation=1.5))
    values = dict(velocity=0.5, reference=0.3, separation=0.5, time_s=1e-3) | change
    _, out = controller.step(state, _input(**values))
    assert math.isfinite(out.force_N) and abs(out.force_N) <= ROBOT.max_force_N
    if "separation" in change or "closing" in change:
        assert out.force_N < 0.0  # no trustworthy room: brake
    if "position" in change or "velocity" in change:
        assert out.force_N == 0.0


def test_bad_controller_arguments_are_refused_by_name():
    with pytest.raises(ValueError, match="robot"):
        SsmController("robot")
    with pytest.raises(ValueError, match=r"ssm\.control_period_s"):
        SsmController(ROBOT, SsmParams(control_period_s=2e-3))
    with pytest.raises(ValueError, match="stiffness_N_per_m"):
        SsmParams(stiffness_N_per_m=-1.0)


# ------------------------------------------------- closed loop on the slider

_OMEGA_RAD_PER_S = 0.01  # a sinusoid this slow is a constant-speed line over 3 s


def _constant_speed_scenario(robot_speed, human_speed, duration_s=3.0):
    return load_scenario().with_values(
        {
            "duration_s": duration_s,
            "reference": Sinusoid(
                offset_m=0.0,
                amplitude_m=robot_speed / _OMEGA_RAD_PER_S,
                angular_frequency_rad_per_s=_OMEGA_RAD_PER_S,
            ),
            "obstacle.path": Sinusoid(
                offset_m=2.5,
                amplitude_m=-human_speed / _OMEGA_RAD_PER_S,
                angular_frequency_rad_per_s=_OMEGA_RAD_PER_S,
            ),
        }
    )


@pytest.fixture(scope="module", params=[0.0, 0.5], ids=["static", "walking"])
def approach(request):
    human_speed = request.param
    scenario = _constant_speed_scenario(1.0, human_speed)
    logs = {name: simulate(build_slider_diagram(scenario, name)) for name in ("SSM", "IC")}
    return scenario, human_speed, logs


@pytest.mark.slow
def test_ssm_on_the_slider_stops_before_the_protective_distance(approach):
    """x_V runs at 1 m/s into an obstacle standing still or walking at 0.5 m/s."""
    scenario, human_speed, logs = approach
    log = logs["SSM"]
    gap = log.obstacle_position_m - log.robot_position_m
    velocity = log.robot_velocity_m_per_s
    at_rest_m = protective_distance_m(0.0, human_speed, scenario.ssm)
    contact = np.flatnonzero(np.abs(log.interaction_force_N) > 0.0)
    end = contact[0] if contact.size else len(gap)
    # The robot came to rest before any contact, outside S_p(0).
    assert velocity.max() > 0.9
    rest = np.flatnonzero(velocity[:end] < 0.01)
    rest = rest[rest > np.argmax(velocity)]
    assert rest.size, "the robot never came to rest before the contact"
    assert gap[rest[0]] >= at_rest_m
    # Until then S_p(v_R) fits in the gap the sensor saw: the separation is a
    # sample held for up to one sensor period T_s (plus one control tick).
    lag = round(scenario.estimator.sample_period_s / scenario.robot.control_period_s) + 1
    protective = np.array(
        [protective_distance_m(v, human_speed, scenario.ssm) for v in velocity[: rest[0]]]
    )
    seen_gap = np.concatenate([np.full(lag, gap[0]), gap[: rest[0] - lag]])
    assert np.all(protective <= seen_gap[: rest[0]] + 1e-3)
    # IC on the same approach runs through S_p into the obstacle.
    ic = logs["IC"]
    ic_gap = ic.obstacle_position_m - ic.robot_position_m
    ic_protective = np.array(
        [protective_distance_m(v, human_speed, scenario.ssm) for v in ic.robot_velocity_m_per_s]
    )
    assert np.any(ic_protective > ic_gap)
    assert np.max(np.abs(ic.interaction_force_N)) > 10.0


def test_a_glitched_huge_speed_keeps_the_state_finite():
    controller = SsmController(ROBOT)
    state, _ = controller.step(controller.initial_state(), _input(separation=1.5))
    state, out = controller.step(state, _input(velocity=1e200, separation=0.5, time_s=1e-3))
    assert all(math.isfinite(value) for value in state)
    assert -ROBOT.max_force_N <= out.force_N < 0.0  # brakes, within F_m
