"""A run past its wall-time limit is stopped, and a campaign records it as the sample's error.

issue 29's whole-body search met two draws that each held a worker for over
15 minutes (msea_drake.diagrams.run.limit_wall_time): the arm's campaign
runs every sample with ``SAMPLE_WALL_TIME_LIMIT_S``.
"""

import pytest

from msea_drake.campaign.engine import run_one
from msea_drake.diagrams.run import limit_wall_time
from msea_drake.scenes.arm import campaign
from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm
from msea_drake.scenes.arm.scenario import load_arm_scenario


def _short():
    return load_arm_scenario().with_values({"duration_s": 0.05})


def test_a_run_past_its_limit_stops_with_an_error_naming_it():
    built = build_arm_diagram(_short(), "IC")
    with pytest.raises(RuntimeError, match=r"wall-time limit of 1e-09 s \(wall_time_limit_s\)"):
        simulate_arm(built, wall_time_limit_s=1e-9)
    # A limit it stays within changes nothing.
    unlimited = simulate_arm(build_arm_diagram(_short(), "IC"))
    limited = simulate_arm(build_arm_diagram(_short(), "IC"), wall_time_limit_s=600.0)
    assert (limited.robot_position_rad == unlimited.robot_position_rad).all()


def test_a_limit_must_be_positive():
    with pytest.raises(ValueError, match="wall_time_limit_s"):
        limit_wall_time(None, 0.0)


def test_the_campaign_records_a_stopped_sample_as_its_error(monkeypatch):
    monkeypatch.setattr(campaign, "SAMPLE_WALL_TIME_LIMIT_S", 1e-9)
    record = run_one(campaign.run_sample, 3, _short(), "IC")
    assert record["sample"] == 3 and record["controller"] == "IC"
    assert "wall-time limit" in record["error"]
