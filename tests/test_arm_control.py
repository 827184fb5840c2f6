"""IC, SEA and MSEA on the 7-DOF arm: what must hold (hydroelastic contact).

One module-scoped simulation per controller of the packaged arm scenario
(6 s, hydroelastic contact), shared by every assert. The IC run also checks,
at every plant step through its strike on the hand, that the ContactResults
forces add up to the hand's generalized contact force.
"""

import numpy as np
import pytest

from msea_drake.scenes.arm.cases import CASE_CLAIM_BOUNDS, claims_hold, transient_claims
from msea_drake.scenes.arm.diagram import build_arm_diagram, contact_force_on_body_N, simulate_arm
from msea_drake.scenes.arm.job import (
    MAX_SLIDING_RATIO,
    MIN_IMPACT_SPEED_M_PER_S,
    arm_metrics,
    catch_up_ticks,
    free_motion_ticks,
    paired_free_rmse_ratio,
)
from msea_drake.scenes.arm.scenario import load_arm_scenario

pytestmark = pytest.mark.slow

CONTROLLERS = ("IC", "SEA", "MSEA")
#: IC's strike on the hand happens at about 2.52 s (the sweep through y = 0).
PROBE_WINDOW_S = (2.45, 2.65)


@pytest.fixture(scope="module")
def scenario():
    return load_arm_scenario()


@pytest.fixture(scope="module")
def runs(scenario):
    """(built, log, metrics, probe records) per controller."""
    results = {}
    for name in CONTROLLERS:
        built = build_arm_diagram(scenario, name)
        records = []
        probe = None
        if name == "IC":
            arm = built.scene.arm
            plant = arm.plant

            def probe(root_context, arm=arm, plant=plant, records=records):
                plant_context = plant.GetMyContextFromRoot(root_context)
                contact_results = arm.contact_results_output_port.Eval(plant_context)
                for obstacle in arm.obstacles:
                    generalized = plant.get_generalized_contact_forces_output_port(
                        obstacle.model_instance
                    ).Eval(plant_context)
                    summed = contact_force_on_body_N(arm, contact_results, obstacle.body.index())
                    records.append((summed, np.array(generalized)))

        log = simulate_arm(built, probe=probe, probe_window_s=PROBE_WINDOW_S)
        metrics = arm_metrics(built, log, scenario.scene.contact_model)
        results[name] = (built, log, metrics, records)
    return results


def metrics_of(runs, name):
    return runs[name][2]


def test_one_controller_tick_per_plant_step(runs):
    for name, (built, log, _, _) in runs.items():
        assert log.steps == 6000
        assert log.ticks == log.steps, name
        # The arm's model evaluation too (the cache entry of ArmTaskController):
        # once per step, plus once for the loggers' last sample at t = T.
        assert built.scene.task.num_ticks_computed == log.steps + 1, name


def test_runs_are_finite_and_every_contact_is_within_the_iso_limit(runs):
    for name in CONTROLLERS:
        metrics = metrics_of(runs, name)
        assert metrics["all_finite"], name
        assert metrics["all_contacts_respect_transient_limit"], name


def test_ic_strikes_the_hand_at_a_realistic_speed(runs):
    contacts = [c for c in metrics_of(runs, "IC")["contacts"] if c["body_region"] == "hand"]
    strike = max(contacts, key=lambda c: c["closing_speed_m_per_s"])
    # A reference sweep at 0.63 m/s: the finger meets the hand head-on at
    # about the sweep speed, tens of newtons.
    assert 0.4 <= strike["closing_speed_m_per_s"] <= 1.0
    assert strike["head_on_impact"]
    assert strike["impact_peak_force_N"] > 30.0
    assert strike["stage_at_touch"] in ("II", "III")  # IC ignores the FSM's warning


def test_msea_halves_the_peak_force_and_the_closing_speed(runs):
    ic, msea = metrics_of(runs, "IC"), metrics_of(runs, "MSEA")
    assert msea["contacts"], "MSEA is meant to meet the hand too (Stage III)"
    assert msea["peak_interaction_force_N"] <= 0.5 * ic["peak_interaction_force_N"]
    assert msea["closing_speed_at_contact_m_per_s"] <= 0.5 * ic["closing_speed_at_contact_m_per_s"]


def test_msea_stage3_energy_along_u_stays_at_e_safe(runs, scenario):
    msea = metrics_of(runs, "MSEA")
    assert msea["stage_time_s"]["III"] > 0.1
    assert msea["max_energy_stage3_J"] <= scenario.msea.safe_energy_J + 1e-9


def test_msea_free_motion_tracking_beats_ic_and_sea(runs):
    """On the ticks free in both runs (the claims' paired comparison)."""
    logs = {name: runs[name][1] for name in CONTROLLERS}
    assert paired_free_rmse_ratio(logs["MSEA"], logs["IC"]) <= 1.0
    assert paired_free_rmse_ratio(logs["MSEA"], logs["SEA"]) < 1.0
    rmse = {name: metrics_of(runs, name)["tracking_rmse_free_m"] for name in CONTROLLERS}
    # Each on its own free ticks, too, on this seed; the sweep's lag is
    # centimetres, not decimetres.
    assert rmse["MSEA"] <= rmse["IC"]
    assert rmse["MSEA"] < rmse["SEA"]
    assert rmse["MSEA"] < 0.05


def test_the_paired_ratio_compares_the_same_ticks(runs, scenario):
    """paired_free_rmse_ratio by hand: the masks' intersection, tick for tick."""
    msea, ic = runs["MSEA"][1], runs["IC"][1]
    both = free_motion_ticks(msea) & free_motion_ticks(ic)
    # MSEA's Stage II and IC's contacts leave out different ticks.
    assert both.sum() < min(free_motion_ticks(msea).sum(), free_motion_ticks(ic).sum())
    expected = np.sqrt(np.mean(msea.tcp_error_m[both] ** 2)) / np.sqrt(
        np.mean(ic.tcp_error_m[both] ** 2)
    )
    assert paired_free_rmse_ratio(msea, ic) == pytest.approx(expected, rel=1e-12)
    assert paired_free_rmse_ratio(ic, ic) == pytest.approx(1.0, rel=1e-12)
    # The catch-up's Stage I ticks come after a Stage II or III only.
    catch_up = catch_up_ticks(msea, scenario.estimator.perception_range_m)
    stage = np.rint(msea.stage).astype(int)
    first_non_free = np.flatnonzero(stage != 1)[0]
    assert not catch_up[:first_non_free].any()
    assert np.all(stage[catch_up] == 1) and catch_up.any()


def test_msea_carries_no_more_toward_the_hand_in_stage_i_than_ic(runs, scenario):
    """The catch-up after Stage II (docs/arm.md): the stage1_near_* claims.

    Within dbar < 10 cm in Stage I, MSEA's largest energy along u on ticks
    that close in on the hand is at most the largest energy IC's spring
    holds in its run, and its largest true closing speed there at most IC's
    within 10 cm (``CASE_CLAIM_BOUNDS["transient"]``: <= 1 each). With
    eq. (12)'s constant E_max in Stage I (``proximity_energy_range_m: 0``)
    the energy claim is 2.0 (docs/arm.md's table; 2.00 measured with that
    limit forced in the core); the shipped 0.25 m range gives 0.73.
    """
    controllers = {name: metrics_of(runs, name) for name in CONTROLLERS}
    msea = controllers["MSEA"]
    # Not vacuous: MSEA is in Stage I within 10 cm of the hand, closing in
    # (the claim reads a missing figure as 0).
    assert msea["stage1_near_energy_toward_J"] is not None
    assert msea["stage1_near_closing_speed_m_per_s"] is not None
    claims, _ = transient_claims(controllers, scenario)
    held = claims_hold("transient", claims)
    bounds = CASE_CLAIM_BOUNDS["transient"]
    for name in ("msea_stage1_near_energy_over_ic", "msea_stage1_near_closing_speed_over_ic"):
        assert bounds[name] == 1.0, name  # docs/arm.md's bound
        assert claims[name] is not None, name
        assert held[name] is True, (name, claims[name])
        assert claims[name] <= bounds[name], (name, claims[name])


def test_head_on_impacts_follow_the_iso_transient_model(runs):
    """F = v sqrt(mu k), k the simulated contact's (see analyse_contact)."""
    impacts = [
        contact
        for name in CONTROLLERS
        for contact in metrics_of(runs, name)["contacts"]
        if contact["head_on_impact"]
    ]
    # IC's and SEA's strikes on the hand. MSEA's touch is no impact: arm.yaml's
    # contact speed limit (0.2 m/s, docs/interpretation.md) brings it below
    # the 0.2 m/s an impact is judged from.
    assert len(impacts) >= 2
    assert not any(c["head_on_impact"] for c in metrics_of(runs, "MSEA")["contacts"])
    for contact in impacts:
        assert contact["closing_speed_m_per_s"] >= MIN_IMPACT_SPEED_M_PER_S
        assert (
            contact["sliding_speed_m_per_s"] <= MAX_SLIDING_RATIO * contact["closing_speed_m_per_s"]
        )
        assert abs(contact["impact_model_error"]) <= 0.15, contact
        # The quadratic hydroelastic law is softer than the ISO hand at this
        # energy: the ISO spring alone would overpredict.
        assert contact["iso_predicted_peak_force_N"] > contact["impact_peak_force_N"]


def test_contact_results_add_up_to_the_generalized_contact_force(runs):
    records = runs["IC"][3]
    assert records
    in_contact = [summed for summed, _ in records if np.linalg.norm(summed) > 1.0]
    assert len(in_contact) > 20  # the strike is inside the probe window
    worst_N = max(float(np.abs(summed - generalized).max()) for summed, generalized in records)
    assert worst_N < 1e-9


def test_stage_ii_brakes_along_u_before_the_touch(runs):
    """MSEA's strike: Stage II before the touch, slower than IC's at the touch."""
    msea = metrics_of(runs, "MSEA")
    strike = max(msea["contacts"], key=lambda c: c["closing_speed_m_per_s"])
    assert strike["stage_at_touch"] in ("II", "III")
    stages = [interval for interval in msea["stage_intervals"] if interval["stage"] == "II"]
    assert any(interval["start_s"] < strike["start_s"] for interval in stages)
