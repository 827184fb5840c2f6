"""ISO/TS 15066 formulas and the body-region table."""

import math

import pytest

from msea_drake.core.iso15066 import (
    BODY_REGIONS,
    body_region,
    iso13855_human_speed_m_per_s,
    max_transient_speed_m_per_s,
    protective_separation_distance_m,
    reduced_mass_kg,
    transferred_energy_J,
)


def test_transient_limit_is_twice_the_quasi_static_one_and_energies_match_the_spring():
    for region in BODY_REGIONS.values():
        assert region.transient_force_N == 2.0 * region.quasi_static_force_N
        # Tabulated energies (sara-shield) agree with F_T^2 / (2 k) within 7 %;
        # the derived ones exactly.
        spring_J = transferred_energy_J(region.transient_force_N, region.stiffness_N_per_m)
        assert region.energy_limit_J == pytest.approx(spring_J, rel=0.07)
    chest = body_region("chest")
    assert (chest.stiffness_N_per_m, chest.effective_mass_kg) == (25e3, 40.0)
    assert chest.transient_force_N == 280.0


def test_unknown_region_is_refused_with_the_allowed_names():
    with pytest.raises(ValueError, match="hand_fingers"):
        body_region("elbow")


def test_allowed_speed_converts_all_kinetic_energy_into_the_limit_force():
    # A mass mu at speed v compressing a spring k peaks at F with
    # 1/2 mu v^2 = F^2 / (2 k): the speed of eq. A.6 gives exactly F_T.
    region = body_region("hand_fingers")
    mu = reduced_mass_kg(region.effective_mass_kg, 1.0)
    assert mu == pytest.approx(0.6 / 1.6)
    speed = max_transient_speed_m_per_s(region.transient_force_N, mu, region.stiffness_N_per_m)
    kinetic_J = 0.5 * mu * speed**2
    assert kinetic_J == pytest.approx(
        transferred_energy_J(region.transient_force_N, region.stiffness_N_per_m), rel=1e-12
    )
    # And a numerical spring-mass impact at that speed peaks at F_T (0.1 %).
    x, v, dt, peak = 0.0, speed, 1e-7, 0.0
    while v > 0.0:
        v -= region.stiffness_N_per_m * x / mu * dt
        x += v * dt
        peak = max(peak, region.stiffness_N_per_m * x)
    assert peak == pytest.approx(region.transient_force_N, rel=1e-3)


def test_protective_distance_is_the_travel_of_human_and_robot_until_standstill():
    v_r, v_h, T_r, a, C, Z_d, Z_r = 1.2, 1.6, 0.1, 5.0, 0.05, 0.02, 0.01
    # Step through reaction and braking: both travel until the robot stops.
    dt, t, robot_m, human_m, speed = 1e-5, 0.0, 0.0, 0.0, v_r
    while speed > 0.0:
        if t >= T_r:
            speed = max(speed - a * dt, 0.0)
        robot_m += speed * dt
        human_m += v_h * dt
        t += dt
    expected = robot_m + human_m + C + Z_d + Z_r
    computed = protective_separation_distance_m(v_r, v_h, T_r, a, C, Z_d, Z_r)
    assert computed == pytest.approx(expected, abs=1e-4)
    # Moving apart counts as standing still.
    assert protective_separation_distance_m(-1.0, -1.0, T_r, a, C) == pytest.approx(C)


def test_iso13855_speed_switches_at_half_a_metre():
    assert iso13855_human_speed_m_per_s(0.6) == 1.6
    assert iso13855_human_speed_m_per_s(0.5) == 2.0
    assert iso13855_human_speed_m_per_s(math.nan) == 2.0
