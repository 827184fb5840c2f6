"""The whole-body search's worst trial, kept as a regression test (issue 29).

``docs/falsify/whole_body_peak_over_ic.yaml`` is trial 46 of the whole-body
search (docs/campaigns.md): T_s 24 ms, one sample in ten lost, a staleness
limit of 30 ms. With stale estimates read as "adjacent" at once, parts of the
person 0.3 m away became the critical obstacle for 18 ms at a time and took
the law's axis from the hand the arm was pressing: MSEA 98.2 N against IC's
60.9 N, and E_III 18.6 E_SAFE along the abdomen's axis. Read as their last
distance less what the gap can have closed since (docs/interpretation.md, "A
stale estimate"), the same scenario gave 13.8 N against 37.6 N and E_III
1.00 E_SAFE (13.3 N since the neighbour guard's press limit).
"""

import dataclasses
from pathlib import Path

import pytest

from msea_drake.controllers.registry import IC, MSEA
from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm
from msea_drake.scenes.arm.run_metrics import arm_metrics
from msea_drake.scenes.arm.scenario import load_arm_scenario

TRIAL_46 = Path(__file__).resolve().parents[1] / "docs" / "falsify" / "whole_body_peak_over_ic.yaml"


def _run(scenario, controller: str) -> dict:
    model = scenario.scene.contact_model
    built = build_arm_diagram(scenario, controller, contact_model=model)
    return arm_metrics(built, simulate_arm(built), model)


@pytest.mark.slow
def test_trial_46_msea_stays_below_ic_and_within_e_safe():
    scenario = load_arm_scenario(TRIAL_46)
    assert scenario.estimator.unseen_human_speed_m_per_s == 2.0  # the default
    assert scenario.estimator.max_sample_age_s < 2.0 * scenario.estimator.sample_period_s
    ic = _run(scenario, IC)
    msea = _run(scenario, MSEA)
    assert ic["peak_interaction_force_N"] > 20.0  # the scenario still hits under IC
    # The claim is MSEA at most IC + 0.5 N; measured 0.37 x IC.
    assert msea["peak_interaction_force_N"] <= 0.5 * ic["peak_interaction_force_N"]
    safe_J = scenario.msea.safe_energy_J
    assert msea["max_energy_stage3_J"] <= 1.05 * safe_J
    assert msea["all_finite"] and not msea["fault_latched"]


@pytest.mark.slow
def test_trial_46_breaks_e_safe_when_stale_reads_as_adjacent():
    """The mechanism: the immediate fail-safe gives the axis to a far part."""
    scenario = load_arm_scenario(TRIAL_46)
    estimator = dataclasses.replace(scenario.estimator, unseen_human_speed_m_per_s=None)
    msea = _run(dataclasses.replace(scenario, estimator=estimator), MSEA)
    assert msea["max_energy_stage3_J"] > 5.0 * scenario.msea.safe_energy_J
