"""Tests of the scalar impedance laws, eqs. (4)-(6), (12), (13), (18), (20), (21).

Module under test: ``msea_drake.core.laws``. Every random test is
derandomized (reproducible) and has no deadline (no timing assertions).
"""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from msea_drake.core import laws
from msea_drake.core.controllers import max_stable_damping_N_s_per_m
from msea_drake.core.params import MseaParams, RobotLimits, SeaLimits

# Absolute tolerance of the energy caps, as fixed by the issue. The capped
# stiffness is 2 (E - K) / e^2, so E_tot(k) = K + (E - K)(1 + delta) with
# |delta| of a few ulp: for limits <= 1e3 J the rounding is <= 1e-12 J, three
# orders of magnitude below 1e-9 J.
ENERGY_TOL_J = 1e-9

masses = st.floats(min_value=0.1, max_value=100.0)
stiffnesses = st.floats(min_value=1e-3, max_value=1e4)
energy_limits = st.floats(min_value=1e-3, max_value=1e3)
errors = st.floats(min_value=-10.0, max_value=10.0)
velocities = st.floats(min_value=-10.0, max_value=10.0)
power_limits = st.floats(min_value=1e-3, max_value=100.0)
saturations = st.floats(min_value=1e-2, max_value=1e4)
forces = st.floats(min_value=-1e3, max_value=1e3)

_MSEA = MseaParams()
_SEA = SeaLimits()
# (nominal stiffness, energy limit) of Stage I (eq. 12), Stage III (eq. 20)
# and the SEA baseline, Section V values.
SECTION_V_ENERGY_LAWS = {
    "stage_I_eq12": (_MSEA.free_motion_stiffness_N_per_m, _MSEA.max_energy_J),
    "stage_III_eq20": (_MSEA.contact_stiffness_N_per_m, _MSEA.safe_energy_J),
    "sea": (_SEA.stiffness_N_per_m, _SEA.energy_limit_J),
}


def test_impedance_energy_and_power_formulas():
    # Eq. (4): F = k e - b v; eq. (5): E = m v^2 / 2 + k e^2 / 2; eq. (6): P = F v.
    # Values chosen to be exact in binary floating point.
    assert laws.impedance_force_N(100.0, 20.0, 0.5, 0.25) == 45.0
    assert laws.total_energy_J(2.0, 100.0, 0.5, 0.25) == 0.0625 + 12.5
    assert laws.controller_power_W(45.0, 0.25) == 11.25
    assert laws.critical_damping_N_s_per_m(1.0, 100.0) == 20.0  # eq. (13)
    assert laws.critical_damping_N_s_per_m(1.0, -5.0) == 0.0  # never negative


@pytest.mark.parametrize("law", sorted(SECTION_V_ENERGY_LAWS))
@settings(deadline=None, derandomize=True, max_examples=200)
@given(mass=masses, error=errors, velocity=velocities)
def test_section_v_energy_caps(law, mass, error, velocity):
    nominal, limit = SECTION_V_ENERGY_LAWS[law]
    k = laws.energy_limited_stiffness_N_per_m(nominal, limit, mass, error, velocity)
    assert 0.0 <= k <= nominal
    if 0.5 * mass * velocity * velocity < limit:
        assert laws.total_energy_J(mass, k, error, velocity) <= limit + ENERGY_TOL_J


@settings(deadline=None, derandomize=True, max_examples=500)
@given(
    nominal=stiffnesses,
    limit=energy_limits,
    mass=masses,
    error=errors,
    velocity=velocities,
)
def test_energy_cap_random(nominal, limit, mass, error, velocity):
    k = laws.energy_limited_stiffness_N_per_m(nominal, limit, mass, error, velocity)
    kinetic_J = 0.5 * mass * velocity * velocity
    assert 0.0 <= k <= nominal
    energy_J = laws.total_energy_J(mass, k, error, velocity)
    if kinetic_J < limit:
        assert energy_J <= limit + ENERGY_TOL_J
    else:
        # Kinetic energy alone exceeds the limit: the spring is switched off.
        assert k == 0.0
    # Not more conservative than needed: the nominal k is kept when it fits,
    # and a capped k puts E_tot on the limit (same rounding argument as
    # ENERGY_TOL_J, relative because E_tot scales with the limit).
    if laws.total_energy_J(mass, nominal, error, velocity) <= limit:
        assert k == nominal
    elif 0.0 < k < nominal:
        assert energy_J == pytest.approx(limit, rel=1e-12, abs=ENERGY_TOL_J)


@settings(deadline=None, derandomize=True, max_examples=500)
@given(
    mass=masses,
    stiffness=st.floats(min_value=0.0, max_value=1e4),
    limit=power_limits,
    error=errors,
    velocity=velocities,
)
def test_power_law_eq21(mass, stiffness, limit, error, velocity):
    b = laws.power_limited_damping_N_s_per_m(mass, stiffness, limit, error, velocity)
    critical = laws.critical_damping_N_s_per_m(mass, stiffness)
    assert b >= critical >= 0.0  # never below critical damping, never negative
    force = laws.impedance_force_N(stiffness, b, error, velocity)
    power_W = laws.controller_power_W(force, velocity)
    # b (k e v - P) / v^2 then times v^2: a few ulp of |k e v| + P of rounding.
    tol_W = 1e-12 * (abs(stiffness * error * velocity) + limit)
    if abs(velocity) >= 1e-9:  # the law is active (the module's speed floor)
        assert power_W <= limit + tol_W
        critical_power_W = laws.controller_power_W(
            laws.impedance_force_N(stiffness, critical, error, velocity), velocity
        )
        if critical_power_W > limit + tol_W:
            # Eq. (21) picks b so that P_c equals the limit exactly.
            assert power_W == pytest.approx(limit, abs=tol_W)
        elif critical_power_W < limit - tol_W:  # (skip the rounding boundary)
            assert b == critical


@settings(deadline=None, derandomize=True, max_examples=300)
@given(
    mass=masses,
    stiffness=st.floats(min_value=0.0, max_value=1e4),
    limit=power_limits,
    error=errors,
    velocity=velocities,
    max_damping=st.floats(min_value=0.0, max_value=1e4),
)
def test_power_law_respects_damping_clip(mass, stiffness, limit, error, velocity, max_damping):
    b = laws.power_limited_damping_N_s_per_m(mass, stiffness, limit, error, velocity, max_damping)
    unclipped = laws.power_limited_damping_N_s_per_m(mass, stiffness, limit, error, velocity)
    assert 0.0 <= b <= max_damping
    assert b == min(unclipped, max_damping)


@pytest.mark.parametrize("law", ["stage_III_eq20", "sea"])
@settings(deadline=None, derandomize=True, max_examples=500)
@given(error=errors, velocity=st.floats(min_value=-3.0, max_value=3.0))
def test_power_limit_holds_with_the_controllers_damping_clip(law, error, velocity):
    """P_c <= P_SAFE also with the m / T_R clip, for the Section V parameters.

    With the energy cap, |k e| <= sqrt(2 k_0 E), so the damping eq. (21) needs
    is at most k_0 E / (2 P) (maximum of (|k e| v - P) / v^2 over v): 100 N s/m
    for Stage III, 30 N s/m for SEA, far below m_R / T_R = 1000 N s/m.
    """
    robot = RobotLimits()
    mass = robot.mass_kg
    nominal, energy_limit = SECTION_V_ENERGY_LAWS[law]
    power_limit = _MSEA.safe_power_W if law == "stage_III_eq20" else _SEA.power_limit_W
    assert nominal * energy_limit / (2.0 * power_limit) <= (
        max_stable_damping_N_s_per_m(mass, robot.control_period_s)
    )
    k = laws.energy_limited_stiffness_N_per_m(nominal, energy_limit, mass, error, velocity)
    b = laws.power_limited_damping_N_s_per_m(
        mass,
        k,
        power_limit,
        error,
        velocity,
        max_stable_damping_N_s_per_m(mass, robot.control_period_s),
    )
    power_W = laws.impedance_force_N(k, b, error, velocity) * velocity
    # Rounding of (k e v - P) / v^2 * v^2 with |k e v| <= sqrt(2 k E) * 3 < 100 W.
    assert power_W <= power_limit + 1e-12 * 100.0


def test_power_law_below_speed_floor_is_critical():
    # |v| < 1e-9 m/s: eq. (21) cannot be evaluated, critical damping is kept.
    assert laws.power_limited_damping_N_s_per_m(1.0, 100.0, 0.5, 1.0, 1e-12) == 20.0
    assert laws.power_limited_damping_N_s_per_m(1.0, 100.0, 0.5, 1.0, 0.0) == 20.0


@settings(deadline=None, derandomize=True, max_examples=500)
@given(
    stiffness=st.floats(min_value=0.0, max_value=1e4),
    error=errors,
    velocity=velocities,
    desired=forces,
    saturation=saturations,
)
def test_tracking_damping_eq18_remark7(stiffness, error, velocity, desired, saturation):
    b = laws.tracking_damping_N_s_per_m(stiffness, error, velocity, desired, saturation)
    assert 0.0 <= b <= saturation  # Remark 7: never negative, never above b_sat
    numerator_N = stiffness * error - desired
    if abs(velocity) < 1e-9:
        # b_raw diverges: saturated if it would be positive, else no damping.
        assert b == (saturation if numerator_N > 0.0 else 0.0)
        return
    raw = numerator_N / velocity  # eq. (18)
    if raw <= 0.0:
        assert b == 0.0
    else:
        # tanh(x) <= x: the saturation only ever removes damping.
        # (abs 1e-300: subnormal raw loses relative precision.)
        assert b <= raw * (1.0 + 1e-15) + 1e-300
        assert b == pytest.approx(saturation * math.tanh(raw / saturation), rel=1e-15)


@settings(deadline=None, derandomize=True, max_examples=300)
@given(
    stiffness=st.floats(min_value=0.0, max_value=1e3),
    error=st.floats(min_value=-1.0, max_value=1.0),
    velocity=st.floats(min_value=0.01, max_value=5.0),
    desired=st.floats(min_value=-100.0, max_value=0.0),
    saturation=st.floats(min_value=10.0, max_value=1e3),
)
def test_tracking_damping_realises_the_planned_force(
    stiffness, error, velocity, desired, saturation
):
    b = laws.tracking_damping_N_s_per_m(stiffness, error, velocity, desired, saturation)
    raw = (stiffness * error - desired) / velocity
    force = laws.impedance_force_N(stiffness, b, error, velocity)
    if 0.0 < raw <= 0.5 * saturation:
        # Unsaturated: eq. (4) gives F_Cp up to the tanh deficit,
        # raw - b_sat tanh(raw / b_sat) <= raw r^2 / 3 with r = raw / b_sat
        # (Taylor bound of tanh), i.e. |F - F_Cp| <= |k e - F_Cp| r^2 / 3.
        ratio = raw / saturation
        bound_N = abs(stiffness * error - desired) * ratio * ratio / 3.0
        assert abs(force - desired) <= bound_N + 1e-9
    elif raw > 0.0:
        # Saturated: less damping than eq. (18) asks, so F >= F_Cp (v > 0).
        assert force >= desired - 1e-9


# ------------------------------------------------ Stage II after its profile


def test_residual_braking_is_off_away_from_the_obstacle_and_at_e_safe():
    brake = laws.residual_braking_damping_N_s_per_m
    assert brake(2.0, -0.5, 0.1, 0.05, 100.0) == 0.0  # moving away
    assert brake(2.0, 0.0, 0.1, 0.05, 100.0) == 0.0
    assert brake(2.0, math.nan, 0.1, 0.05, 100.0) == 0.0
    # 1/2 2 kg (0.3 m/s)^2 = 0.09 J <= E_SAFE = 0.1 J: nothing to brake.
    assert brake(2.0, 0.3, 0.1, 0.05, 100.0) == 0.0


@pytest.mark.parametrize("distance_m", [0.0, -0.03, math.nan, -math.inf])
def test_residual_braking_with_no_room_uses_the_whole_force(distance_m):
    # F_m,u = 100 N at 0.5 m/s: b = F / v = 200 N s/m.
    assert laws.residual_braking_damping_N_s_per_m(2.0, 0.5, 0.1, distance_m, 100.0) == 200.0


def test_residual_braking_with_nothing_ahead_is_off():
    assert laws.residual_braking_damping_N_s_per_m(2.0, 0.5, 0.1, math.inf, 100.0) == 0.0


@given(
    mass_kg=st.floats(0.2, 20.0),
    speed_m_per_s=st.floats(0.01, 3.0),
    safe_energy_J=st.floats(0.01, 2.0),
    distance_m=st.floats(0.005, 0.5),
)
def test_residual_braking_reaches_the_safe_speed_within_the_distance(
    mass_kg, speed_m_per_s, safe_energy_J, distance_m
):
    """With room and force to spare, b v / m is the deceleration that leaves
    exactly E_SAFE after D: v^2 - 2 a D = 2 E_SAFE / m."""
    b = laws.residual_braking_damping_N_s_per_m(
        mass_kg, speed_m_per_s, safe_energy_J, distance_m, 1e9
    )
    kinetic_J = 0.5 * mass_kg * speed_m_per_s**2
    if kinetic_J <= safe_energy_J:
        assert b == 0.0
        return
    deceleration = b * speed_m_per_s / mass_kg
    remaining_J = 0.5 * mass_kg * (speed_m_per_s**2 - 2.0 * deceleration * distance_m)
    assert remaining_J == pytest.approx(safe_energy_J, rel=1e-9, abs=1e-12)


@given(
    mass_kg=st.floats(0.5, 10.0),
    speed_m_per_s=st.floats(0.2, 2.0),
    distance_m=st.floats(0.01, 0.3),
)
def test_a_point_mass_braked_tick_by_tick_arrives_with_at_most_e_safe(
    mass_kg, speed_m_per_s, distance_m
):
    """The law re-evaluated every 1 ms tick (zero-order hold, semi-implicit
    Euler, as the plant) on a point mass closing on a wall D away: the energy
    left at the wall stays within E_SAFE (the hold lags one tick: +2 %)."""
    safe_energy_J, period_s, max_force_N = 0.1, 1e-3, 1e4
    position_m, velocity = 0.0, speed_m_per_s
    while position_m < distance_m and velocity > 0.0:
        b = laws.residual_braking_damping_N_s_per_m(
            mass_kg, velocity, safe_energy_J, distance_m - position_m, max_force_N
        )
        b = min(b, mass_kg / period_s)  # the controller's stability cap
        velocity += -b * velocity / mass_kg * period_s
        position_m += velocity * period_s
    arrival_J = 0.5 * mass_kg * max(velocity, 0.0) ** 2
    assert arrival_J <= 1.02 * safe_energy_J


def test_residual_braking_with_a_contact_speed_limit_brakes_to_the_lesser_speed():
    brake = laws.residual_braking_damping_N_s_per_m
    # 2 kg, E_SAFE 0.1 J: v_s = 0.316 m/s. At 0.3 m/s only a limit below it brakes.
    assert brake(2.0, 0.3, 0.1, 0.05, 100.0) == 0.0
    assert brake(2.0, 0.3, 0.1, 0.05, 100.0, speed_limit_m_per_s=0.4) == 0.0
    assert brake(2.0, 0.3, 0.1, 0.05, 100.0, speed_limit_m_per_s=0.3) == 0.0
    b = brake(2.0, 0.3, 0.1, 0.05, 100.0, speed_limit_m_per_s=0.2)
    # a = (0.3^2 - 0.2^2) / (2 0.05) = 0.5 m/s^2; b = m a / v.
    assert b == pytest.approx(2.0 * 0.5 / 0.3, rel=1e-12)
    # No room: the whole force, as without the limit.
    assert brake(2.0, 0.3, 0.1, 0.0, 100.0, speed_limit_m_per_s=0.2) == pytest.approx(100.0 / 0.3)
