"""The typed scenario: YAML loading, validation at load, dotted updates."""

import math

import pytest

from msea_drake.scenes.slider.scenario import Scenario, load_scenario, scenario_from_yaml


def test_packaged_paper_scenario_is_the_default_scenario():
    # paper.yaml writes out every Section V value; the dataclass defaults are
    # the same numbers, so the two must agree field by field.
    assert load_scenario() == Scenario()
    scenario = load_scenario()
    assert scenario.duration_s == pytest.approx(4 * math.pi)
    assert scenario.msea.max_energy_J == 10.0 and scenario.msea.safe_energy_J == 1.0
    assert scenario.msea.initial_tank_energy_J == 12.5  # s(0) = 5


@pytest.mark.parametrize(
    "text, name",
    [
        ("msea: {foo: 1}", "foo"),
        ("bar: 1", "bar"),
        ("msea: {safe_energy_J: 20.0}", "max_energy_J"),
        ("robot: {mass_kg: -1}", "mass_kg"),
        ("estimator: {window_size: 1}", "window_size"),
        ("msea: {contact_stiffness_N_per_m: 500.0}", "contact_stiffness_N_per_m"),
        ("msea: {safe_power_W: 0.0}", "safe_power_W"),
        ("contact: {plant_time_step_s: 0.002}", "plant_time_step_s"),
        ("sensor: {dropout_probability: 1.0}", "dropout_probability"),
        ("sensor: {closest_pair_search: sometimes}", "closest_pair_search"),
        ("reference: {amplitude_m: 5.0}", "Remark 5"),  # 1/2 m 5^2 = 12.5 J > E_max
        ("duration_s: .nan", "duration_s"),
        ("msea: {switching: {force_margin_N: -1.0}}", "force_margin_N"),
    ],
)
def test_bad_yaml_is_refused_at_load_naming_the_parameter(text, name):
    with pytest.raises(ValueError, match=name):
        scenario_from_yaml(text)


def test_with_values_validates_and_leaves_the_original():
    scenario = Scenario()
    changed = scenario.with_values({"msea.max_energy_J": 20.0, "seed": 3})
    assert changed.msea.max_energy_J == 20.0 and changed.seed == 3
    assert scenario.msea.max_energy_J == 10.0
    with pytest.raises(ValueError, match="safe_energy_J"):
        scenario.with_values({"msea.max_energy_J": 0.5})
    with pytest.raises(ValueError, match="not a scenario field"):
        scenario.with_values({"msea.nope": 1.0})


def test_integers_in_yaml_become_floats():
    scenario = scenario_from_yaml("robot: {mass_kg: 2}")
    assert isinstance(scenario.robot.mass_kg, float) and scenario.robot.mass_kg == 2.0
