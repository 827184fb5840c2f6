"""The arm's cases: the scenario's ``case`` key and the claims it selects."""

import pytest

from msea_drake.config import ScenarioError
from msea_drake.scenes.arm.cases import CASE_CLAIM_BOUNDS, CASE_CLAIMS, CASE_NAMES, claims_hold
from msea_drake.scenes.arm.scenario import arm_scenario_from_yaml, load_arm_scenario


def test_every_case_has_claims_and_bounds():
    assert CASE_NAMES[0] == "transient"
    for case in CASE_NAMES:
        assert case in CASE_CLAIMS and CASE_CLAIM_BOUNDS[case]


def test_the_default_scenario_is_the_transient_case():
    assert load_arm_scenario().case == "transient"


def test_an_unknown_case_is_refused_by_name():
    with pytest.raises(ScenarioError, match="case"):
        arm_scenario_from_yaml("case: juggling\n")


def test_a_claim_holds_at_its_bound_and_fails_above_it():
    bounds = CASE_CLAIM_BOUNDS["transient"]
    at = {name: bound for name, bound in bounds.items()}
    held = claims_hold("transient", at)
    # <= for every claim but the strict one (MSEA must track better than SEA).
    assert held["msea_peak_force_over_ic"] is True
    assert held["msea_free_rmse_over_sea"] is False
    above = {name: bound * 1.01 for name, bound in bounds.items()}
    assert not any(claims_hold("transient", above).values())
    assert claims_hold("transient", {})["msea_peak_force_over_ic"] is None
