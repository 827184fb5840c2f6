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
    with pytest.raises(ValueError, match="hand"):
        body_region("elbow")


def test_allowed_speed_converts_all_kinetic_energy_into_the_limit_force():
    # A mass mu at speed v compressing a spring k peaks at F with
    # 1/2 mu v^2 = F^2 / (2 k): the speed of eq. A.6 gives exactly F_T.
    region = body_region("hand")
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


# ------------------------------------------------- one table, three views


def test_the_body_region_views_come_from_one_table():
    from msea_drake.core import bubble, iso15066

    assert len(iso15066.BODY_REGION_TABLE) == 12
    assert set(bubble.ISO_TS_15066_BODY_REGIONS) == {row.name for row in iso15066.BODY_REGION_TABLE}
    assert len(BODY_REGIONS) == 7
    for row in iso15066.BODY_REGION_TABLE:
        k_N_per_m, mass_kg = bubble.ISO_TS_15066_BODY_REGIONS[row.name]
        assert (k_N_per_m, mass_kg) == (row.stiffness_N_per_mm * 1e3, row.effective_mass_kg)
        assert iso15066.BODY_REGION_ISO_NAMES[row.name] == row.iso_name
        if row.quasi_static_force_N is None:
            assert row.name not in BODY_REGIONS
            continue
        region = body_region(row.name)
        assert region.name == row.name
        assert region.transient_force_limit_N == region.transient_force_N
        assert region.transient_force_N == 2 * row.quasi_static_force_N
        assert (k_N_per_m, mass_kg) == (region.stiffness_N_per_m, region.effective_mass_kg)
    hand = body_region("hand")
    assert (hand.effective_mass_kg, hand.quasi_static_force_limit_N) == (0.6, 140.0)


def test_one_name_per_region_and_the_iso_label_names_the_new_one():
    """The ISO labels are not a second set of keys: they point to the one name."""
    assert {"hand", "forearm", "upper_arm", "chest"} <= set(BODY_REGIONS)
    for label, name in (("hand_fingers", "hand"), ("forearm_wrist", "forearm")):
        with pytest.raises(ValueError, match=f"is called '{name}'"):
            body_region(label)
    with pytest.raises(ValueError, match="must be one of"):
        body_region("elbow")


def test_safe_energy_of_a_region_is_its_spring_energy_at_the_transient_limit():
    hand = body_region("hand")
    assert hand.safe_energy_J == pytest.approx(280.0**2 / (2 * 75e3))
    assert hand.safe_energy_J == pytest.approx(0.5227, abs=1e-4)


# ------------------------------------------------- scenario options


def test_a_scenario_region_sets_the_bubble_and_optionally_k_m_and_e_safe():
    from msea_drake.scenes.slider.scenario import (
        load_scenario,
        scenario_from_yaml,
        scenario_to_yaml,
    )

    base = load_scenario()
    assert base.transient_force_limit_N is None
    plain = base.with_values({"obstacle.body_region": "forearm"})
    forearm = body_region("forearm")
    assert plain.obstacle.bubble.obstacle_mass_kg == forearm.effective_mass_kg == 2.0
    assert plain.obstacle.bubble.obstacle_stiffness_n_per_m == forearm.stiffness_N_per_m
    assert plain.transient_force_limit_N == 320.0
    assert plain.contact == base.contact and plain.msea == base.msea  # options off
    text = (
        "obstacle:\n  body_region: hand\n"
        "body_region:\n  contact_stiffness: true\n  safe_energy: true\n"
    )
    scenario = scenario_from_yaml(text)
    hand = body_region("hand")
    assert scenario.contact.stiffness_N_per_m == hand.stiffness_N_per_m
    assert scenario.msea.safe_energy_J == pytest.approx(hand.safe_energy_J)
    assert scenario.obstacle.bubble.obstacle_mass_kg == 0.6
    # The region wins over explicit values, and the YAML round trip holds.
    explicit = scenario.with_values({"contact.stiffness_N_per_m": 123.0})
    assert explicit.contact.stiffness_N_per_m == hand.stiffness_N_per_m
    assert scenario_from_yaml(scenario_to_yaml(scenario)) == scenario


def test_bad_region_options_are_refused_by_key():
    from msea_drake.scenes.slider.scenario import ScenarioError, scenario_from_yaml

    with pytest.raises(ScenarioError, match=r"body_region\.safe_energy: 'yes'"):
        scenario_from_yaml("body_region:\n  safe_energy: 'yes'\n")
    with pytest.raises(ScenarioError, match=r"obstacle\.body_region"):
        scenario_from_yaml("obstacle:\n  body_region: nose\n")
    # E_SAFE from the back (2.5 J) is fine; a region E_SAFE above E_max is refused.
    with pytest.raises(ValueError, match="safe_energy_J"):
        scenario_from_yaml(
            "obstacle:\n  body_region: back_shoulders\nbody_region:\n  safe_energy: true\n"
            "msea:\n  max_energy_J: 2.0\n"
        )
