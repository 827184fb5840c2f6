"""Campaign sampling: distributions, per-sample seeds, refused draws, body regions."""

import numpy as np
import pytest

from msea_drake.campaign.regions import body_region_values
from msea_drake.campaign.sampling import (
    draw_sample,
    draw_samples,
    draw_values,
    sample_seed_sequences,
)
from msea_drake.campaign.summary import write_scenario_yaml
from msea_drake.core.iso15066 import BODY_REGIONS, transferred_energy_J
from msea_drake.core.spread import (
    Choice,
    LogUniform,
    Normal,
    Spread,
    Uniform,
    distribution_from_data,
    spread_from_data,
)
from msea_drake.scenes.slider.campaign import DEFAULT_SPREAD
from msea_drake.scenes.slider.scenario import Scenario, load_scenario

BASE = Scenario().with_values({"duration_s": 2.0})


def test_same_seed_same_draws_whatever_the_order():
    forward = draw_samples(BASE, DEFAULT_SPREAD, 6, campaign_seed=7)
    backward = [draw_sample(BASE, DEFAULT_SPREAD, 7, index) for index in reversed(range(6))]
    assert [s.values for s in forward] == [s.values for s in reversed(backward)]
    assert [s.scenario for s in forward] == [s.scenario for s in reversed(backward)]
    # A sample alone equals the same sample of a bigger campaign.
    assert draw_sample(BASE, DEFAULT_SPREAD, 7, 4).values == forward[4].values
    # Samples differ from each other and from another campaign seed.
    assert len({s.seed for s in forward}) == 6
    other = draw_samples(BASE, DEFAULT_SPREAD, 6, campaign_seed=8)
    assert all(a.values != b.values for a, b in zip(forward, other, strict=True))


def test_the_file_order_of_keys_does_not_change_the_draws():
    data = DEFAULT_SPREAD.to_data()
    reversed_data = {**data, "parameters": dict(reversed(list(data["parameters"].items())))}
    spread = spread_from_data(reversed_data)
    assert [s.values for s in draw_samples(BASE, spread, 3, 1)] == [
        s.values for s in draw_samples(BASE, DEFAULT_SPREAD, 3, 1)
    ]


def test_default_spread_draws_stay_in_their_ranges_and_are_valid_scenarios():
    samples = draw_samples(BASE, DEFAULT_SPREAD, 40, campaign_seed=3)
    for sample in samples:
        scenario = sample.scenario
        assert -1.5 <= scenario.obstacle.path.amplitude_m <= -0.5
        assert 0.005 <= scenario.estimator.sample_period_s <= 0.05
        assert 0.0 <= scenario.sensor.noise_sigma_m <= 0.015
        assert 50.0 <= scenario.contact.stiffness_N_per_m <= 400.0
        region = BODY_REGIONS[scenario.obstacle.body_region]
        assert scenario.obstacle.bubble.obstacle_mass_kg == region.effective_mass_kg
        assert scenario.obstacle.bubble.obstacle_stiffness_n_per_m == region.stiffness_N_per_m
        assert scenario.seed == sample.seed and scenario.duration_s == 2.0
    assert len({s.scenario.obstacle.body_region for s in samples}) == 4


def test_refused_draws_are_redrawn_and_counted():
    # E_SAFE and E_max from the same range: about half the draws have
    # E_SAFE >= E_max, which MseaParams refuses.
    spread = spread_from_data(
        {
            "parameters": {
                "msea.max_energy_J": {"distribution": "uniform", "low": 2.5, "high": 4.0},
                "msea.safe_energy_J": {"distribution": "uniform", "low": 2.5, "high": 4.0},
            }
        }
    )
    samples = draw_samples(BASE, spread, 30, campaign_seed=11)
    assert all(s.scenario.msea.safe_energy_J < s.scenario.msea.max_energy_J for s in samples)
    refused = [s.refused_draws for s in samples]
    assert 5 <= sum(refused) <= 90
    assert any(s.refusal and "safe_energy_J" in s.refusal for s in samples)
    # The count is what a by-hand replay of the sample's generator finds.
    for sample in samples[:5]:
        rng = np.random.default_rng(sample_seed_sequences(11, sample.index)[0])
        count = 0
        while True:
            values = draw_values(spread, rng)
            if values["msea.safe_energy_J"] < values["msea.max_energy_J"]:
                break
            count += 1
        assert count == sample.refused_draws
        assert values == sample.values


def test_a_spread_that_is_always_refused_fails_after_max_attempts():
    spread = Spread({"msea.safe_energy_J": Uniform(20.0, 30.0)}, max_attempts=5)
    with pytest.raises(ValueError, match="all 5 draws were refused"):
        draw_sample(BASE, spread, 0, 0)


@pytest.mark.parametrize(
    "data, match",
    [
        ({"distribution": "gauss", "mean": 0.0}, "one of"),
        ({"distribution": "uniform", "low": 1.0}, "missing"),
        ({"distribution": "uniform", "low": 1.0, "high": 2.0, "mode": 1}, "unknown"),
        ({"distribution": "log_uniform", "low": 0.0, "high": 2.0}, "low"),
        ({"distribution": "normal", "mean": 0.0, "std": 1.0, "low": 10.0}, "probability"),
        ({"distribution": "choice", "values": []}, "empty"),
        (3.0, "not a distribution"),
    ],
)
def test_bad_distributions_are_refused_naming_the_key(data, match):
    with pytest.raises(ValueError, match=match) as error:
        distribution_from_data("msea.safe_energy_J", data)
    assert "msea.safe_energy_J" in str(error.value)


def test_distributions_keep_their_support_and_spread():
    rng = np.random.default_rng(0)
    log_values = np.array([LogUniform(0.01, 1.0).draw(rng) for _ in range(4000)])
    assert log_values.min() >= 0.01 and log_values.max() <= 1.0
    # log-uniform: half the mass below the geometric mean 0.1.
    assert np.mean(log_values < 0.1) == pytest.approx(0.5, abs=0.03)
    normal = Normal(0.0, 1.0, low=0.0, high=1.0)
    values = np.array([normal.draw(rng) for _ in range(4000)])
    assert values.min() >= 0.0 and values.max() <= 1.0
    # Truncated N(0,1) on [0,1]: mean (phi(0) - phi(1)) / (Phi(1) - Phi(0)) = 0.4599.
    assert values.mean() == pytest.approx(0.4599, abs=0.02)
    choice = Choice(("a", "b"), weights=(3.0, 1.0))
    picks = [choice.draw(rng) for _ in range(4000)]
    assert picks.count("a") / 4000 == pytest.approx(0.75, abs=0.03)


def test_extends_default_replaces_only_the_given_keys():
    spread = spread_from_data(
        {
            "extends_default": True,
            "parameters": {"msea.safe_energy_J": {"distribution": "uniform", "low": 1, "high": 1}},
            "body_region": {"safe_energy": True},
        },
        default=DEFAULT_SPREAD,
    )
    assert set(spread.parameters) == set(DEFAULT_SPREAD.parameters)
    assert spread.parameters["msea.safe_energy_J"] == Uniform(1.0, 1.0)
    assert spread.region_safe_energy and not spread.region_contact_stiffness
    with pytest.raises(ValueError, match="unknown keys"):
        spread_from_data({"parameter": {}})


def test_body_region_values_and_options():
    values = body_region_values("hand", contact_stiffness=True, safe_energy=True)
    assert values["obstacle.body_region"] == "hand"
    assert values["obstacle.bubble.obstacle_mass_kg"] == 0.6
    assert values["contact.stiffness_N_per_m"] == 75e3
    assert values["msea.safe_energy_J"] == pytest.approx(transferred_energy_J(280.0, 75e3))
    scenario = BASE.with_values(values)
    assert scenario.msea.safe_energy_J == pytest.approx(280.0**2 / 150e3)
    assert set(body_region_values("chest")) == {
        "obstacle.body_region",
        "obstacle.bubble.obstacle_mass_kg",
        "obstacle.bubble.obstacle_stiffness_n_per_m",
    }
    with pytest.raises(ValueError, match=r"obstacle\.body_region"):
        BASE.with_values({"obstacle.body_region": "nose"})


def test_sample_scenario_yaml_reads_back_equal(tmp_path):
    sample = draw_samples(BASE, DEFAULT_SPREAD, 1, campaign_seed=5)[0]
    path = write_scenario_yaml(sample.scenario, tmp_path / "sample.yaml")
    assert load_scenario(path) == sample.scenario
