"""The arm claims on the shipped robots, and every shipped robot checked and run healthy.

Every shipped robot (``msea_drake.robot_tables.robot_scenarios``: arm.yaml and
each scenario that sets ``robot.model``) passes the pre-run checks
(``msea_drake.scenes.arm.checks``) and runs healthy and finite for 1.5 s
with IC and MSEA (``test_every_shipped_robot_is_checked_and_runs_healthy``,
fast). The arms that are judged over seeds (docs/arms_judged.md) and fail a
claim there are held to the claims that hold on their worst seed
(``test_the_arms_hold_their_claims_on_their_worst_seed``, slow).

The robots whose claims all hold get every transient claim of
``msea_drake.scenes.arm.cases.CASE_CLAIM_BOUNDS`` (the bounds of
``msea_drake.robot_tables.CLAIM_BOUNDS``), IC, SEA and MSEA 6 s each:

- MSEA's peak contact force <= 0.5 x IC's;
- MSEA's closing speed at contact <= 0.5 x IC's;
- MSEA's largest energy along u in Stage III <= 1.05 E_SAFE;
- MSEA's free-motion TCP RMSE <= IC's and < SEA's (on the ticks free in
  both runs);
- the catch-up after Stage II: MSEA's Stage I energy toward the person
  within 10 cm <= the largest IC's spring holds, its catch-up closing speed
  within 10 cm <= IC's there.

Claims are judged over seeds (docs/robots.md, "The claims over seeds":
seeds 0-7 of every robot). Each robot runs here on its default seed 0 and on
the seed that was worst before the fix of the repeat hold or is the worst
now (``SEEDS``), so a claim that hangs on the sensor noise fails on every
machine, not only on some. Our Panda's seed 0 is tests/test_arm_control.py's.
Each run is the packaged scenario with that seed (``msea-drake arm
--scenario arm_<robot>.yaml --seed S`` gives the same numbers).
"""

import functools
import math
from pathlib import Path

import numpy as np
import pytest
from test_robots import THIRD_PARTY_SCENARIOS, require_robot_data

from msea_drake.robot_tables import ARM_CONTROLLERS, CLAIM_BOUNDS, robot_scenarios, run_summary
from msea_drake.scenes.arm.cases import claims_hold
from msea_drake.scenes.arm.checks import WAYPOINT_COUNT, check_arm_scenario
from msea_drake.scenes.arm.scenario import load_arm_scenario

#: The robots whose every transient claim holds over seeds 0-7 (docs/robots.md).
CLAIMED_ROBOTS = ("arm_ur5.yaml", "arm_xarm7.yaml")

#: (scenario, seed) runs: the worst seed of docs/robots.md's claims over
#: seeds 0-7 for the claim nearest its bound, now and before the contact
#: speed limit (docs/interpretation.md). UR5 seed 1: closing speed 0.281 x
#: IC's before (bound 0.5; its seed 5, 0.472 before MSEA's neighbour guard and
#: 0.273 with it, is tests/test_neighbour_guard.py's mechanism), seed 7 now
#: (0.275); xArm7 seed 0: the flip (free RMSE 1.27 x IC's before its fix),
#: seed 3: closing speed 0.336 before, seed 4 now (0.325, and catch-up
#: closing speed 0.840); Panda seed 1: catch-up closing speed 0.88 x IC's
#: (1.16 on its first approach).
SEEDS = (
    *((name, 0) for name in CLAIMED_ROBOTS),
    ("arm_ur5.yaml", 1),
    ("arm_ur5.yaml", 7),
    ("arm_xarm7.yaml", 3),
    ("arm_xarm7.yaml", 4),
    ("arm.yaml", 1),
)

#: The shipped robots judged in docs/arms_judged.md that fail a claim (an arm
#: claim, or one of the catch-up's): (scenario, its worst seed among the
#: claims that hold, the claims that hold on every seed 0-7). The failing
#: ones, and why, are in that file.
JUDGED_ARMS = (
    (
        "arm_ur3.yaml",
        6,  # closing speed 0.416 x IC's (0.707 on seed 3 before the contact speed limit)
        (
            "msea_peak_force_over_ic",
            "msea_closing_speed_over_ic",
            "msea_stage3_energy_over_safe",
            "msea_free_rmse_over_ic",
            "msea_stage1_near_energy_over_ic",
        ),
    ),
    (
        "arm_ur10.yaml",
        2,  # closing speed 0.334 and peak force 0.187 x IC's
        (
            "msea_peak_force_over_ic",
            "msea_closing_speed_over_ic",
            "msea_stage3_energy_over_safe",
            "msea_free_rmse_over_ic",
            "msea_stage1_near_energy_over_ic",
        ),
    ),
    (
        "arm_z1.yaml",
        4,  # closing speed 0.403 x IC's
        (
            "msea_peak_force_over_ic",
            "msea_closing_speed_over_ic",
            "msea_stage3_energy_over_safe",
            "msea_free_rmse_over_ic",
            "msea_stage1_near_energy_over_ic",
        ),
    ),
    (
        "arm_kinova.yaml",
        4,  # closing speed 0.339 x IC's (and its E_III 1.100 on seed 3, a claim it fails)
        (
            "msea_peak_force_over_ic",
            "msea_closing_speed_over_ic",
            "msea_free_rmse_over_ic",
            "msea_stage1_near_energy_over_ic",
            "msea_stage1_near_closing_speed_over_ic",
        ),
    ),
    (
        "arm_so100.yaml",
        3,  # catch-up closing speed 0.640 x IC's
        (
            "msea_stage3_energy_over_safe",
            "msea_free_rmse_over_ic",
            "msea_stage1_near_energy_over_ic",
            "msea_stage1_near_closing_speed_over_ic",
        ),
    ),
)

#: The health run's length (s): the first approach to the hand and its
#: contact (about 0.8-1.3 s on the default sweep) are inside it.
HEALTH_RUN_S = 1.5


def _ids(name: str, seed: int) -> str:
    return f"{Path(name).stem}-seed{seed}"


@pytest.mark.parametrize("name", robot_scenarios(), ids=lambda name: Path(name).stem)
def test_every_shipped_robot_is_checked_and_runs_healthy(name):
    """The pre-run checks pass, and 1.5 s of IC and MSEA are healthy and finite."""
    if name in THIRD_PARTY_SCENARIOS:
        require_robot_data()
    scenario = load_arm_scenario(name)
    report = check_arm_scenario(scenario)
    assert report["waypoints"] == WAYPOINT_COUNT
    assert 0.0 < report["gravity_share"] <= 0.8
    summary = run_summary(scenario.with_values({"duration_s": HEALTH_RUN_S}), ARM_CONTROLLERS)
    assert set(summary["health"]) == set(ARM_CONTROLLERS)
    for controller in ARM_CONTROLLERS:
        metrics = summary["controllers"][controller]
        assert metrics["all_finite"], controller
        assert math.isfinite(metrics["tracking_rmse_m"]), controller
        assert summary["health"][controller] == "healthy", (controller, summary["health"])


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "seed", "holding"),
    JUDGED_ARMS,
    ids=[_ids(name, seed) for name, seed, _ in JUDGED_ARMS],
)
def test_the_arms_hold_their_claims_on_their_worst_seed(name, seed, holding):
    """docs/arms_judged.md's claims that hold, on the seed nearest a bound (IC and MSEA, 6 s)."""
    require_robot_data()
    summary = run_summary(load_arm_scenario(name).with_values({"seed": seed}), ARM_CONTROLLERS)
    assert all(summary["health"][controller] == "healthy" for controller in ARM_CONTROLLERS)
    claims = summary["claims"]
    held = claims_hold("transient", claims)
    assert {claim: claims[claim] for claim in holding if not held[claim]} == {}
    # Each run touched the person: the ratios compare contacts.
    assert summary["controllers"]["IC"]["contacts"] and summary["controllers"]["MSEA"]["contacts"]


@functools.cache
def summary_of(name: str, seed: int) -> dict:
    return run_summary(load_arm_scenario(name).with_values({"seed": seed}))


@pytest.fixture(params=SEEDS, ids=[_ids(name, seed) for name, seed in SEEDS])
def summary(request):
    name, _ = request.param
    if name in THIRD_PARTY_SCENARIOS:
        require_robot_data()
    return summary_of(*request.param)


@pytest.mark.slow
def test_every_run_is_finite_and_touches_the_person(summary):
    for name in ("IC", "SEA", "MSEA"):
        metrics = summary["controllers"][name]
        assert metrics["all_finite"], name
        # One controller tick per plant step (the logger's final publish aside).
        assert metrics["controller_ticks_per_step"] == pytest.approx(1.0, abs=1e-3)
    # The claims compare contacts: IC must reach the person.
    assert summary["controllers"]["IC"]["contacts"]
    # And IC's and MSEA's runs did what an arm on the task must
    # (scenes/arm/health.py). SEA's energy limit holds its stiffness down on
    # the xArm7: it does not track there (docs/robots.md, "The health
    # verdict"), and that is its only finding.
    health = summary["health"]
    assert health["IC"] == "healthy" and health["MSEA"] == "healthy", health
    if health["SEA"] != "healthy":
        assert summary["scenario"]["name"] == "arm_xarm7", health
        (reason,) = health["SEA"]["reasons"]
        assert reason.startswith("the task was not tracked"), reason


@pytest.mark.slow
def test_msea_halves_the_peak_force_and_the_closing_speed(summary):
    claims = summary["claims"]
    assert claims["msea_peak_force_over_ic"] <= CLAIM_BOUNDS["msea_peak_force_over_ic"]
    assert claims["msea_closing_speed_over_ic"] <= CLAIM_BOUNDS["msea_closing_speed_over_ic"]


def test_msea_stage3_energy_stays_at_e_safe(summary):
    msea = summary["controllers"]["MSEA"]
    assert msea["stage_time_s"]["III"] > 0.0
    assert (
        summary["claims"]["msea_stage3_energy_over_safe"]
        <= (CLAIM_BOUNDS["msea_stage3_energy_over_safe"])
    )


@pytest.mark.slow
def test_msea_tracks_at_least_as_well_as_ic_and_better_than_sea(summary):
    claims = summary["claims"]
    assert claims["msea_free_rmse_over_ic"] <= CLAIM_BOUNDS["msea_free_rmse_over_ic"]
    assert claims["msea_free_rmse_over_sea"] < 1.0


@pytest.mark.slow
def test_the_catch_up_carries_no_more_toward_the_person_than_ic(summary):
    claims = summary["claims"]
    for name in ("msea_stage1_near_energy_over_ic", "msea_stage1_near_closing_speed_over_ic"):
        assert claims[name] is not None, name
        assert claims[name] <= CLAIM_BOUNDS[name], (name, claims[name])


@pytest.mark.slow
def test_every_transient_claim_holds(summary):
    held = claims_hold("transient", summary["claims"])
    assert set(held) == set(CLAIM_BOUNDS)
    assert all(held.values()), {name: summary["claims"][name] for name in held}
    assert summary["claims_note"] is None


@pytest.mark.slow
def test_every_contact_is_judged_against_its_regions_limit(summary):
    for name in ("IC", "SEA", "MSEA"):
        for contact in summary["controllers"][name]["contacts"]:
            limit = contact["transient_force_limit_N"]
            assert np.isfinite(limit) and limit > 0.0
            assert contact["respects_transient_limit"] == (contact["peak_force_N"] <= limit)


def test_every_shipped_robot_is_claimed_or_judged():
    """A robot shipped without a row here would have no claims asserted."""
    judged = {name for name, _, _ in JUDGED_ARMS}
    assert {"arm.yaml", *CLAIMED_ROBOTS, *judged} == set(robot_scenarios())
    assert not judged & set(CLAIMED_ROBOTS)
    # Issue 27's bar: the four arm claims hold on at least six of the eight
    # (each judged arm's list is asserted by its run above).
    arm_claims = {
        "msea_peak_force_over_ic",
        "msea_closing_speed_over_ic",
        "msea_stage3_energy_over_safe",
        "msea_free_rmse_over_ic",
    }
    holding_all = [name for name, _, holding in JUDGED_ARMS if arm_claims <= set(holding)]
    assert 1 + len(CLAIMED_ROBOTS) + len(holding_all) >= 6
