"""Tests of the energy tank, eqs. (22)-(24) (msea_drake.core.tank)."""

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
    initial_J=st.floats(min_value=0.0, max_value=100.0),
    steps=st.lists(
        st.tuples(forces, st.floats(min_value=-0.01, max_value=0.01)),
        min_size=1,
        max_size=200,
    ),
)
def test_energy_change_is_minus_controller_work(initial_J, steps):
    # Unbounded capacity: never clipped, so eq. (22) must hold exactly:
    # H_end - H_0 = -sum(F dx).
    energy_J = initial_J
    for force_N, displacement_m in steps:
        energy_J = tank.charge_tank_J(energy_J, force_N, displacement_m, math.inf)
    work_J = math.fsum(f * dx for f, dx in steps)
    # Each step rounds once at |H| <= 100 + 200 * 1 J: <= 200 * 300 * 2.2e-16
    # = 1.3e-11 J of accumulated rounding.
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
    if force * velocity > 0.0:
        return
    command = tank.gate_force(force, velocity, level, EPS_J, PERIOD_S)
    # Eq. (24): dissipating (or zero-power) forces are never gated, even with
    # an empty tank.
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
    # scaled (not zeroed) so that the predicted draw uses exactly H - eps.
    level_J = EPS_J + 1e-3
    command = tank.gate_force(100.0, 0.5, level_J, EPS_J, PERIOD_S)
    assert command.gated
    assert 0.0 < command.force_N < 100.0
    assert command.force_N == pytest.approx(100.0 * 1e-3 / 0.05, rel=1e-9)
    predicted_level_J = level_J - command.predicted_power_W * PERIOD_S
    # Rounding of budget / draw and of the product: a few ulp of 0.1 J.
    assert predicted_level_J == pytest.approx(EPS_J, abs=1e-15)
    assert command.predicted_power_W == command.force_N * 0.5


def test_small_draw_passes():
    # Draw 5 W * 1 ms = 5 mJ within a 1 J budget: eq. (24) passes it through.
    command = tank.gate_force(10.0, 0.5, EPS_J + 1.0, EPS_J, PERIOD_S)
    assert command == tank.TankCommand(10.0, 5.0, False)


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
