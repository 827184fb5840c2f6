"""A hand that hovers beside the sweep (``arm_hover.yaml``): MSEA keeps tracking.

IC and MSEA, 6 s each, on the packaged hover scenario: the hand sways within
d_P of the arm for the whole run, 3-17 cm from the passing fingers, and no
controller touches it. The claims of the hover case
(``msea_drake.scenes.arm.cases.hover_claims``) must hold, and a 3 s run with
the first reading of Remark 8's memory (no second return until the approach
ends) shows what the repeat hold fixes.
"""

import functools

import numpy as np
import pytest

from msea_drake.scenes.arm.cases import CASE_CLAIM_BOUNDS, case_claims
from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm
from msea_drake.scenes.arm.job import arm_metrics
from msea_drake.scenes.arm.scenario import load_arm_scenario

pytestmark = pytest.mark.slow


@functools.cache
def scenario():
    return load_arm_scenario("arm_hover")


@functools.cache
def run(name: str, repeat_hold_s: float | None = None, duration_s: float | None = None):
    hover = scenario()
    if repeat_hold_s is not None:
        hover = hover.with_values({"msea.switching.repeat_hold_s": repeat_hold_s})
    built = build_arm_diagram(hover, name)
    log = simulate_arm(built, duration_s=duration_s)
    return log, arm_metrics(built, log, hover.scene.contact_model)


def test_the_hand_lingers_within_perception_range_and_is_never_touched():
    for name in ("IC", "MSEA"):
        log, metrics = run(name)
        assert metrics["contacts"] == [], name
        perceived = log.metric["perceived_distance_m"]
        # Within d_P (0.3 m) on every tick: one approach for the whole run.
        assert perceived.max() < scenario().estimator.perception_range_m, name
        assert np.mean(perceived < 0.1) > 0.3, name


def test_the_hover_claims_hold():
    metrics = {name: run(name)[1] for name in ("IC", "MSEA")}
    claims, held, note = case_claims(metrics, scenario())
    assert note is None
    assert all(held.values()), (claims, CASE_CLAIM_BOUNDS["hover"])
    # MSEA visits Stage II on every pass, and returns from it every time.
    stages = metrics["MSEA"]["stage_time_s"]
    assert stages["II"] > 1.0 and stages["III"] == 0.0
    assert metrics["MSEA"]["stage_switches"] >= 8


def test_a_receding_hand_ends_the_approach_so_no_hold_costs_the_tracking():
    """repeat_hold_s = 1e6 (no second return until the approach ends), first 3 s.

    Before an approach ended when the hand receded, this reading held Stage
    II until the hand left d_P: measured 1.71 s in Stage II and a TCP RMSE of
    0.076 m, against 1.28 s and 0.027 m with the 0.5 s hold. The swaying hand
    recedes by more than d_delta between passes, so now each pass is its own
    approach and the two readings give the same run (0.89 s in Stage II
    each).
    """
    _, held = run("MSEA", repeat_hold_s=1e6, duration_s=3.0)
    _, hold = run("MSEA", duration_s=3.0)
    assert held["stage_time_s"]["II"] <= hold["stage_time_s"]["II"] + 0.1
    assert held["tracking_rmse_no_contact_m"] <= 1.2 * hold["tracking_rmse_no_contact_m"]
    # and both below what the hold to d_P cost (1.71 s, 0.076 m).
    assert held["stage_time_s"]["II"] < 1.4
    assert held["tracking_rmse_no_contact_m"] < 0.04
