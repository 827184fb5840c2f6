"""The arm claims on every shipped third-party robot (IC, SEA and MSEA, 6 s each).

The same four claims as on our Panda (tests/test_arm_control.py), with the
bounds of ``msea_drake.robots.table.CLAIM_BOUNDS``:

- MSEA's peak contact force <= 0.5 x IC's;
- MSEA's closing speed at contact <= 0.5 x IC's;
- MSEA's largest energy along u in Stage III <= 1.05 E_SAFE;
- MSEA's free-motion TCP RMSE <= IC's and < SEA's.

Each run is the packaged scenario as it is (``msea-drake arm --scenario
arm_<robot>.yaml`` gives the same numbers); docs/robots.md tabulates them.
"""

import functools
import tempfile
from pathlib import Path

import numpy as np
import pytest
from test_robots import THIRD_PARTY_SCENARIOS, require_robot_data

from msea_drake.robots.table import CLAIM_BOUNDS
from msea_drake.scenes.arm.job import run_arm
from msea_drake.scenes.arm.scenario import load_arm_scenario

pytestmark = pytest.mark.slow


@functools.cache
def summary_of(name: str) -> dict:
    scenario = load_arm_scenario(name)
    with tempfile.TemporaryDirectory() as out:
        result = run_arm(scenario, Path(out), replay=False, figures=False, printer=lambda *_: None)
    return result.summary


@pytest.fixture(params=THIRD_PARTY_SCENARIOS)
def summary(request):
    require_robot_data()
    return summary_of(request.param)


def test_every_run_is_finite_and_touches_the_person(summary):
    for name in ("IC", "SEA", "MSEA"):
        metrics = summary["controllers"][name]
        assert metrics["all_finite"], name
        # One controller tick per plant step (the logger's final publish aside).
        assert metrics["controller_ticks_per_step"] == pytest.approx(1.0, abs=1e-3)
    # The claims compare contacts: IC must reach the person.
    assert summary["controllers"]["IC"]["contacts"]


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


def test_msea_tracks_at_least_as_well_as_ic_and_better_than_sea(summary):
    claims = summary["claims"]
    assert claims["msea_free_rmse_over_ic"] <= CLAIM_BOUNDS["msea_free_rmse_over_ic"]
    assert claims["msea_free_rmse_over_sea"] < 1.0


def test_every_contact_is_judged_against_its_regions_limit(summary):
    for name in ("IC", "SEA", "MSEA"):
        for contact in summary["controllers"][name]["contacts"]:
            limit = contact["transient_force_limit_N"]
            assert np.isfinite(limit) and limit > 0.0
            assert contact["respects_transient_limit"] == (contact["peak_force_N"] <= limit)
