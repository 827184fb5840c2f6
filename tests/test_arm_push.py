"""A person who pushes the arm (``arm_push.yaml``): the push case's claims, closed loop.

IC and MSEA (with the Stage III yield law) on the packaged push scenario,
1.9 s each, hydroelastic contact: the hand drives into the finger of a TCP
that holds still at 0.78 m/s, pushes it back and retracts.
"""

import numpy as np
import pytest

from msea_drake.campaign.falsify import OBJECTIVES
from msea_drake.core import push
from msea_drake.core.fsm import Stage
from msea_drake.scenes.arm.cases import case_claims
from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm
from msea_drake.scenes.arm.job import arm_metrics
from msea_drake.scenes.arm.scenario import load_arm_scenario

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def scenario():
    return load_arm_scenario("arm_push.yaml")


@pytest.fixture(scope="module")
def runs(scenario):
    results = {}
    for name in ("IC", "MSEA"):
        built = build_arm_diagram(scenario, name)
        log = simulate_arm(built)
        results[name] = (log, arm_metrics(built, log, scenario.scene.contact_model))
    return results


def test_the_person_really_pushes(runs, scenario):
    assert scenario.case == "push" and scenario.msea.push_response == "yield"
    for name, (_, metrics) in runs.items():
        (strike, *_) = metrics["contacts"]
        # The hand, not the robot, closes in, at 0.5-1.0 m/s along u.
        assert 0.5 <= strike["closing_speed_m_per_s"] <= 1.0, name
        assert abs(strike["robot_approach_speed_m_per_s"]) < 0.05, name
        assert metrics["person_injected_work_J"] > 10 * scenario.msea.safe_energy_J, name


def test_the_push_case_claims_hold(runs, scenario):
    controllers = {name: metrics for name, (_, metrics) in runs.items()}
    claims, held, note = case_claims(controllers, scenario)
    assert note is None
    assert held == {
        "msea_robot_energy_stage3_over_safe": True,
        "msea_peak_force_over_ic": True,
    }, claims
    # The person's work is booked, not the robot's: the energy along u in
    # Stage III is well above E_SAFE (the push's kinetic energy).
    msea = controllers["MSEA"]
    assert msea["max_energy_stage3_J"] > 1.5 * scenario.msea.safe_energy_J


def test_the_search_objective_of_the_push_claim_reads_the_robots_share(runs, scenario):
    """``robot_stage3_energy_over_safe`` is the push claim's figure; the whole energy is not."""
    controllers = {name: metrics for name, (_, metrics) in runs.items()}
    claims, _, _ = case_claims(controllers, scenario)
    robot, extras = OBJECTIVES["robot_stage3_energy_over_safe"].value(controllers, scenario)
    assert robot == pytest.approx(claims["msea_robot_energy_stage3_over_safe"], rel=1e-12)
    assert robot <= 1.05
    assert extras["person_injected_work_J"] > 10 * scenario.msea.safe_energy_J
    whole, _ = OBJECTIVES["stage3_energy_over_safe"].value(controllers, scenario)
    assert whole > 1.5 and whole == pytest.approx(
        extras["stage3_energy_J"] / scenario.msea.safe_energy_J
    )
    assert OBJECTIVES["robot_stage3_energy_over_safe"].scenes == ("arm",)


def test_the_books_balance(runs):
    """dK = dW_C + dW_H along u, within 5 % of the person's work in each Stage III stay.

    On the point mass the books are exact up to the integrator's own loss
    (tests/test_push.py); on the arm the contact force acts at the patch,
    not exactly at the closest point C, its components orthogonal to u
    accelerate C along u through the arm's inertia coupling, and u turns as
    the finger rolls on the hand. Measured: 0.9 % (IC) and 1.3 % (MSEA).
    """
    for name, (_, metrics) in runs.items():
        assert metrics["energy_books_residual_J"] <= 0.05 * metrics["person_injected_work_J"], name


def test_msea_yields_without_pushing_back_or_rebounding(runs, scenario):
    log, metrics = runs["MSEA"]
    _, ic = runs["IC"]
    stage3 = np.rint(log.telemetry["applied_stage"]) == int(Stage.AT_CONTACT)
    bound_N = push.yield_force_limit_N(
        scenario.msea.contact_stiffness_N_per_m, scenario.msea.safe_energy_J
    )
    # Toward the person: never more than F_Y = sqrt(2 k_0 E_SAFE) = 20 N.
    assert log.telemetry["force_N"][stage3].max() <= bound_N * (1.0 + 1e-9)
    # One contact (no second one after the push), and the robot comes back
    # toward the person slower than IC's spring sends it back.
    assert len(metrics["contacts"]) == 1
    assert metrics["rebound_speed_m_per_s"] < 0.8 * ic["rebound_speed_m_per_s"]
    assert metrics["person_injected_work_J"] < 0.5 * ic["person_injected_work_J"]
