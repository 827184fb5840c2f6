"""Tests of the energy tank, eqs. (22)-(24) (msea_drake.core.tank)."""

import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from msea_drake.core import tank

EPS_J = 0.1  # Section V tank floor eps
PERIOD_S = 1e-3  # T_R

forces = st.floats(min_value=-100.0, max_value=100.0)
velocities = st.floats(min_value=-5.0, max_value=5.0)
tank_levels = st.floats(min_value=-1.0, max_value=20.0)


def test_energy_state_round_trip():
    assert tank.tank_energy_J(5.0) == 12.5  # s(0) = 5 gives H(0) = 12.5 J
    assert tank.tank_state_from_energy(12.5) == 5.0
    assert tank.tank_state_from_energy(-3.0) == 0.0  # s >= 0


@settings(deadline=None, derandomize=True, max_examples=200)
@given(
    initial_J=st.floats(min_value=200.0, max_value=300.0),
    steps=st.lists(
        st.tuples(forces, st.floats(min_value=-0.01, max_value=0.01)),
        min_size=1,
        max_size=200,
    ),
)
def test_energy_change_is_minus_controller_work(initial_J, steps):
    # Unbounded capacity, and H(0) >= 200 J above the 200 x 1 J of work the
    # steps can draw: never clipped (the tank is held in [0, H_max]), so
    # eq. (22) must hold exactly: H_end - H_0 = -sum(F dx).
    energy_J = initial_J
    for force_N, displacement_m in steps:
        energy_J = tank.charge_tank_J(energy_J, force_N, displacement_m, math.inf)
    work_J = math.fsum(f * dx for f, dx in steps)
    # Each step rounds once at |H| <= 300 + 200 * 1 J: <= 200 * 500 * 2.2e-16
    # = 2.2e-11 J of accumulated rounding.
    assert energy_J - initial_J == pytest.approx(-work_J, abs=1e-10)


@settings(deadline=None, derandomize=True, max_examples=200)
@given(
    steps=st.lists(
        st.tuples(forces, st.floats(min_value=-0.01, max_value=0.01)),
        min_size=1,
        max_size=200,
    ),
)
def test_capacity_bounds_the_tank(steps):
    capacity_J = 12.5
    energy_J = capacity_J
    for force_N, displacement_m in steps:
        before_J = energy_J
        energy_J = tank.charge_tank_J(energy_J, force_N, displacement_m, capacity_J)
        assert energy_J <= capacity_J
        assert energy_J == min(before_J - force_N * displacement_m, capacity_J)


@settings(deadline=None, derandomize=True, max_examples=500)
@given(force=forces, velocity=velocities, level=tank_levels)
def test_non_positive_power_passes_unchanged(force, velocity, level):
    # Without the acceleration term the worst-case reach is s v T_R: a force
    # against the motion (or at rest) dissipates and eq. (24) passes it
    # through, even with an empty tank. (The sign test uses the velocity, not
    # the product F v, which can underflow to 0 for tiny values.)
    if (force > 0.0 and velocity > 0.0) or (force < 0.0 and velocity < 0.0):
        return
    command = tank.gate_force(force, velocity, level, EPS_J, PERIOD_S)
    assert command.force_N == force
    assert command.predicted_power_W == force * velocity
    assert not command.gated


@pytest.mark.parametrize("level_J", [EPS_J, EPS_J - 1e-12, 0.0, -1.0])
@pytest.mark.parametrize("force_N, velocity", [(10.0, 0.5), (-3.0, -2.0)])
def test_gated_to_zero_at_or_below_floor(level_J, force_N, velocity):
    # Eq. (23): u = 0 when H <= eps and P_c > 0.
    command = tank.gate_force(force_N, velocity, level_J, EPS_J, PERIOD_S)
    assert command.force_N == 0.0
    assert command.predicted_power_W == 0.0
    assert command.gated


def test_budgeted_gating_slightly_above_floor():
    # DEVIATION documented in tank.py: H slightly above eps and a draw
    # P_c T_R = 50 W * 1 ms = 50 mJ far above the 1 mJ budget. The force is
    # scaled (not zeroed) to f = F b / (b + c F): its draw f c stays below b.
    level_J = EPS_J + 1e-3
    command = tank.gate_force(100.0, 0.5, level_J, EPS_J, PERIOD_S)
    assert command.gated
    assert command.force_N == pytest.approx(100.0 * 1e-3 / (1e-3 + 0.05), rel=1e-12)
    predicted_level_J = level_J - command.predicted_power_W * PERIOD_S
    assert EPS_J < predicted_level_J < level_J
    assert command.predicted_power_W == command.force_N * 0.5


def test_small_draw_is_reduced_by_its_share_of_the_budget():
    # Draw 5 W * 1 ms = 5 mJ against a 1 J budget: the force keeps
    # 1 / (1 + 0.005) of its value (continuous gating, no threshold).
    command = tank.gate_force(10.0, 0.5, EPS_J + 1.0, EPS_J, PERIOD_S)
    assert command.force_N == pytest.approx(10.0 / 1.005, rel=1e-12)
    assert command.gated


def test_slow_backward_motion_does_not_open_the_gate():
    # The defect of issue 8: H at eps, the robot drifts backwards at 7 mm/s
    # and the stage law pushes forward with 17 N. P_c = F v < 0 now, but
    # within one period the force turns the velocity around (17 N on 1 kg:
    # 17 mm/s per ms), so it would inject energy: with a_m = 100 m/s^2 the
    # worst-case reach v T + a_m T^2 > 0 and the empty tank passes nothing.
    command = tank.gate_force(17.0, -0.007, EPS_J, EPS_J, PERIOD_S, 100.0)
    assert command.force_N == 0.0
    assert command.gated
    # Moving backwards faster than a_m T_R, the force only brakes: passed.
    command = tank.gate_force(17.0, -0.2, EPS_J, EPS_J, PERIOD_S, 100.0)
    assert command.force_N == 17.0


def test_gated_force_is_continuous_in_velocity_and_level():
    # No threshold: a small change of v or H changes the force a little.
    velocities = [-0.05 + 1e-4 * i for i in range(1000)]
    forces_N = [
        tank.gate_force(17.0, v, EPS_J + 1e-3, EPS_J, PERIOD_S, 100.0).force_N for v in velocities
    ]
    steps = [abs(b - a) for a, b in itertools.pairwise(forces_N)]
    # Largest slope of b / (b + c F): F^2 T / b per (m/s), times the 0.1 mm/s grid.
    assert max(steps) <= 17.0**2 * PERIOD_S / 1e-3 * 1e-4 * 1.01


@pytest.mark.parametrize(
    "args",
    [
        (math.nan, 1.0, 1.0),
        (10.0, math.nan, 1.0),
        (10.0, 1.0, math.nan),
        (math.inf, 1.0, 1.0),
        (10.0, -math.inf, 1.0),
        (10.0, 1.0, math.inf),
        (1e308, 1e308, 1e308),
        (-1e308, 1e308, 5e-324),
    ],
)
def test_non_finite_or_huge_inputs_give_a_finite_bounded_force(args):
    force_N, velocity, level_J = args
    command = tank.gate_force(force_N, velocity, level_J, EPS_J, PERIOD_S, 100.0)
    assert math.isfinite(command.force_N) and math.isfinite(command.predicted_power_W)
    if math.isfinite(force_N):
        assert abs(command.force_N) <= abs(force_N)
    else:
        assert command.force_N == 0.0


@settings(deadline=None, derandomize=True, max_examples=500)
@given(force=forces, velocity=velocities, level=tank_levels)
def test_gating_never_plans_below_floor(force, velocity, level):
    command = tank.gate_force(force, velocity, level, EPS_J, PERIOD_S)
    assert math.isfinite(command.force_N)
    # Never amplifies and never reverses the stage law's force.
    assert abs(command.force_N) <= abs(force)
    assert command.force_N * force >= 0.0
    if command.predicted_power_W > 0.0:
        # A positive draw is only allowed within the budget H - eps
        # (rounding: a few ulp of H <= 20 J).
        predicted_J = level - command.predicted_power_W * PERIOD_S
        assert predicted_J >= EPS_J - 1e-14
    if level <= EPS_J and force * velocity > 0.0:
        assert command.force_N == 0.0


@settings(deadline=None, derandomize=True, max_examples=200)
@given(
    initial_J=st.floats(min_value=EPS_J, max_value=2.0),
    steps=st.lists(st.tuples(forces, velocities), min_size=1, max_size=300),
)
def test_floor_holds_when_the_prediction_is_exact(initial_J, steps):
    # If the robot moves exactly v T_R in a period (the prediction of the
    # budgeted gating), gating then charging never takes H below eps.
    energy_J = initial_J
    for force_N, velocity in steps:
        command = tank.gate_force(force_N, velocity, energy_J, EPS_J, PERIOD_S)
        energy_J = tank.charge_tank_J(energy_J, command.force_N, velocity * PERIOD_S, 12.5)
        # Rounding of the scale and of H - F dx: a few ulp of H <= 12.5 J.
        assert energy_J >= EPS_J - 1e-14
