"""Tests of the Stage II braking plan, eqs. (14)-(16) (msea_drake.core.braking_plan).

The plan's deceleration profile is integrated numerically from v0 through the
public ``BrakingPlan.deceleration_m_per_s2`` (not through the module's closed
forms): on a grid aligned with the profile's three phases the deceleration is
linear in every cell, so the trapezoid rule gives the speed, and Simpson's
rule (exact for the piecewise-quadratic speed) the distance, both up to
rounding only. That lets the tolerances below be tight.
"""

import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from msea_drake.core.braking_plan import BrakingPlan, plan_braking

CELLS_PER_PHASE = 64  # even, for Simpson's rule
# Differences of a linear function sampled at rounded times: a few ulp of
# decel (<= a_m) plus j_m times a few ulp of tau (<= a few s), relative to a_m
# far below 1e-12.
JERK_ROUNDING = 1e-12


def _integrate(plan: BrakingPlan, v0: float) -> tuple[float, float, float, float]:
    """Returns (end speed, distance, max |decel|, jerk excess) of the profile.

    The jerk excess is max(|decel_i+1 - decel_i| - j_m (tau_i+1 - tau_i)) over
    the grid, in m/s^2: <= 0 up to rounding when |jerk| <= j_m. It is not
    divided by the cell width, so that a phase of a few ns (a* ~ 0) does not
    turn the rounding of tau into a large apparent jerk.
    """
    breakpoints = [
        0.0,
        plan.ramp_up_s,
        plan.ramp_up_s + plan.plateau_s,
        plan.duration_s,
    ]
    speed = v0
    distance = 0.0
    max_decel = abs(plan.deceleration_m_per_s2(0.0))
    jerk_excess = -math.inf
    for start, end in itertools.pairwise(breakpoints):
        if end <= start:
            continue
        h = (end - start) / CELLS_PER_PHASE
        # Sample strictly inside the phase at its ends (1e-12 of the cell) so
        # a breakpoint is evaluated with the formula of the phase it closes.
        taus = [start + i * h for i in range(CELLS_PER_PHASE + 1)]
        taus[0] = start + 1e-12 * h
        taus[-1] = end - 1e-12 * h
        decels = [plan.deceleration_m_per_s2(tau) for tau in taus]
        speeds = [speed]
        for i in range(CELLS_PER_PHASE):
            speeds.append(speeds[-1] - 0.5 * h * (decels[i] + decels[i + 1]))
            step = abs(decels[i + 1] - decels[i])
            jerk_excess = max(jerk_excess, step - plan.jerk_m_per_s3 * (taus[i + 1] - taus[i]))
        # Simpson's rule over the phase (even cell count): exact for the
        # speed, which is quadratic in tau within a phase.
        distance += (h / 3.0) * (
            speeds[0] + speeds[-1] + 4.0 * sum(speeds[1:-1:2]) + 2.0 * sum(speeds[2:-1:2])
        )
        speed = speeds[-1]
        max_decel = max(max_decel, max(abs(d) for d in decels))
    return speed, distance, max_decel, jerk_excess


def _assert_end_speed(speed: float, end_speed: float, v0: float) -> None:
    """End speed check, tolerant of the ill-conditioned sqrt near a stop.

    The integration is exact up to rounding (~1e-13 m/s), but the target
    sqrt(v0^2 - 2 dE / m) itself is ill-conditioned when dE ~ E_kin: a
    rounding of v0^2 (~ulp(v0^2), 4e-16 m^2/s^2 here) moves it by up to
    sqrt(4 ulp(v0^2)) ~ 4e-8 m/s. So the squares are compared (1e-12 m^2/s^2
    per (m/s)^2 of v0^2: ~5000 ulp of rounding room), and the speed itself to
    1e-9 m/s away from a stop.
    """
    assert speed >= -1e-9  # never reverses
    assert speed * speed == pytest.approx(end_speed * end_speed, abs=1e-12 * max(v0 * v0, 1.0))
    if end_speed > 1e-3:
        assert speed == pytest.approx(end_speed, abs=1e-9)


@st.composite
def braking_problems(draw):
    """Random (m, a_m, j_m, v0, F_Cp0, dE) whose end speed is reachable.

    With the jerk limit, a robot already decelerating at decel_0 > 0 removes
    at least decel_0^2 / (2 j_m) of speed before the force can reach zero, so
    the target speed drop v0 - v_end must be at least that (see the report
    on the opposite case in test_plan_with_unreachable_end_speed).
    """
    mass = draw(st.floats(min_value=0.5, max_value=5.0))
    max_force = draw(st.floats(min_value=20.0, max_value=200.0))
    jerk = draw(st.floats(min_value=200.0, max_value=5000.0))
    v0 = draw(st.floats(min_value=0.05, max_value=3.0))
    kinetic = 0.5 * mass * v0 * v0
    dE = draw(st.floats(min_value=0.01, max_value=2.0)) * kinetic
    end_speed = math.sqrt(max(v0 * v0 - 2.0 * dE / mass, 0.0))
    speed_drop = v0 - end_speed
    a_max = max_force / mass
    fraction = draw(st.floats(min_value=-1.0, max_value=0.99))
    # Braking already: decel_0 up to 99 % of the reachable one. At 100 %
    # (decel_0^2 = 2 j_m (v0 - v_end)) the only admissible profile is one
    # straight ramp to zero, whose distance is fixed, so no longer D could
    # be met either.
    if fraction >= 0.0:
        decel_0 = fraction * min(a_max, math.sqrt(2.0 * jerk * speed_drop))
    else:  # pushing towards the obstacle at entry
        decel_0 = fraction * a_max
    return mass, a_max, jerk, v0, -mass * decel_0, dE, end_speed


@settings(deadline=None, derandomize=True, max_examples=150)
@given(problem=braking_problems(), extra=st.floats(min_value=0.01, max_value=5.0))
def test_exact_plan_feasible_distance(problem, extra):
    mass, a_max, jerk, v0, force0, dE, end_speed = problem
    shortest = plan_braking(v0, force0, dE, 0.0, mass, a_max, jerk)
    _, shortest_m, _, _ = _integrate(shortest, v0)
    distance = shortest_m + extra * abs(shortest_m) + 1e-3
    plan = plan_braking(v0, force0, dE, distance, mass, a_max, jerk)
    assert plan is not None
    speed, covered, max_decel, jerk_excess = _integrate(plan, v0)
    # End speed sqrt(max(v0^2 - 2 dE / m, 0)): the profile removes exactly
    # the energy eq. (14) asks for (capped at stopping).
    _assert_end_speed(speed, end_speed, v0)
    # Covers D: 60 bisection steps on a* leave ~1e-12 m; brief asks ~1e-6.
    assert covered == pytest.approx(distance, abs=1e-6)
    # Limits: |decel| <= a_m and |jerk| <= j_m (see JERK_ROUNDING).
    assert max_decel <= a_max * (1.0 + 1e-12)
    assert jerk_excess <= JERK_ROUNDING * a_max
    # The profile starts from the force held before entry (no step) and ends
    # at zero force, eq. (16).
    assert plan.force_N(0.0, mass) == pytest.approx(force0, rel=1e-12, abs=1e-12)
    assert plan.deceleration_m_per_s2(plan.duration_s) == pytest.approx(0.0, abs=1e-9 * a_max)
    assert plan.plateau_deceleration_m_per_s2 >= 0.0
    assert plan.deceleration_m_per_s2(-1e-3) == 0.0
    assert plan.deceleration_m_per_s2(plan.duration_s + 1e-3) == 0.0


@settings(deadline=None, derandomize=True, max_examples=150)
@given(problem=braking_problems(), fraction=st.floats(min_value=0.0, max_value=0.99))
def test_exact_plan_infeasible_distance_is_the_shortest(problem, fraction):
    mass, a_max, jerk, v0, force0, dE, end_speed = problem
    shortest = plan_braking(v0, force0, dE, 0.0, mass, a_max, jerk)
    _, shortest_m, _, _ = _integrate(shortest, v0)
    distance = fraction * shortest_m
    plan = plan_braking(v0, force0, dE, distance, mass, a_max, jerk)
    speed, covered, max_decel, jerk_excess = _integrate(plan, v0)
    assert plan == shortest  # the same hardest plan for any too-short D
    assert covered > distance
    _assert_end_speed(speed, end_speed, v0)
    assert max_decel <= a_max * (1.0 + 1e-12)
    assert jerk_excess <= JERK_ROUNDING * a_max
    # "As hard as the limits allow": a* = a_m unless the two ramps alone
    # would then remove more than v0 - v_end; then a* is the largest value
    # whose ramps remove exactly that: (2 a*^2 - decel_0^2) / (2 j_m) for
    # a* >= decel_0 (bisection to ~1e-15 relative).
    decel_0 = -force0 / mass
    a_star = plan.plateau_deceleration_m_per_s2
    ramps_at_max = (2.0 * a_max**2 - decel_0**2) / (2.0 * jerk)
    if ramps_at_max <= v0 - end_speed:
        assert a_star == a_max
    else:
        expected = math.sqrt(0.5 * (2.0 * jerk * (v0 - end_speed) + decel_0**2))
        if a_star >= decel_0:
            assert a_star == pytest.approx(expected, rel=1e-9)
        else:
            # Only at the reachability edge decel_0^2 = 2 j_m (v0 - v_end):
            # then every a* <= decel_0 gives the same profile, one straight
            # ramp from decel_0 to 0, and the bisection may stop at any.
            assert expected == pytest.approx(decel_0, rel=1e-6)
            assert plan.duration_s == pytest.approx(decel_0 / jerk, rel=1e-6)


@pytest.mark.parametrize(
    "velocity, energy",
    [(1.0, 0.0), (1.0, -1.0), (0.0, 1.0), (-0.5, 1.0)],
)
@pytest.mark.parametrize("mode", ["exact", "literal"])
def test_nothing_to_brake_gives_none(velocity, energy, mode):
    assert plan_braking(velocity, 0.0, energy, 1.0, 1.0, 100.0, 1000.0, mode) is None


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("position", range(4))
def test_non_finite_inputs_give_none(bad, position):
    values = [1.0, 0.0, 0.5, 1.0]
    values[position] = bad
    assert plan_braking(*values, 1.0, 100.0, 1000.0) is None


def test_unknown_mode_raises():
    with pytest.raises(ValueError, match="mode"):
        plan_braking(1.0, 0.0, 0.5, 1.0, 1.0, 100.0, 1000.0, mode="fast")


@settings(deadline=None, derandomize=True, max_examples=300)
@given(
    v0=st.floats(min_value=1e-3, max_value=5.0),
    force0=st.floats(min_value=-150.0, max_value=150.0),
    dE=st.floats(min_value=1e-4, max_value=20.0),
    distance=st.floats(min_value=-1.0, max_value=5.0),
)
def test_literal_plan_is_finite_and_bounded(v0, force0, dE, distance):
    mass, a_max, jerk = 1.0, 100.0, 1000.0
    plan = plan_braking(v0, force0, dE, distance, mass, a_max, jerk, "literal")
    assert plan is not None
    assert all(math.isfinite(value) for value in plan)
    assert 0.0 <= plan.plateau_deceleration_m_per_s2 <= a_max
    assert plan.ramp_up_s >= 0.0
    assert plan.plateau_s >= 0.0
    assert plan.ramp_down_s >= 0.0
    _, _, max_decel, jerk_excess = _integrate(plan, v0)
    assert max_decel <= a_max * (1.0 + 1e-12)
    assert jerk_excess <= JERK_ROUNDING * a_max


def test_plan_with_unreachable_end_speed():
    # Already braking at decel_0 = 100 m/s^2 at v0 = 0.5 m/s: with j_m =
    # 1000 m/s^3 the force needs 0.1 s to return to zero and removes
    # decel_0^2 / (2 j_m) = 5 m/s meanwhile, more than v0. The exact mode
    # then returns the fastest ramp back to zero (a* -> 0, no plateau),
    # whose profile would reverse the robot to -4.5 m/s: the end speed of
    # eq. (14) cannot be met from this state. Documented here, see report.
    plan = plan_braking(0.5, -100.0, 1.0, 1.0, 1.0, 100.0, 1000.0)
    speed, covered, max_decel, _ = _integrate(plan, 0.5)
    assert plan.ramp_up_s == pytest.approx(0.1, rel=1e-12)
    assert plan.plateau_s == 0.0
    assert plan.plateau_deceleration_m_per_s2 < 1e-9
    assert speed == pytest.approx(0.5 - 5.0, abs=1e-9)
    assert covered < 0.0  # net displacement, the robot would come back
    assert max_decel <= 100.0
