"""Campaigns on the 7-DOF arm scene: the registered run, the outputs, the ISO verdict."""

import json

import pandas as pd
import pytest

from msea_drake.campaign.sampling import draw_samples
from msea_drake.cli import main
from msea_drake.core.iso15066 import body_region
from msea_drake.scenes.arm.campaign import DEFAULT_SPREAD, arm_run_violations, run_sample
from msea_drake.scenes.arm.scenario import load_arm_scenario
from msea_drake.scenes.registry import get_scene


def test_the_arm_scene_is_registered_with_its_own_controllers_and_duration():
    spec = get_scene("arm")
    assert spec.controllers == ("IC", "SEA", "SSM", "PFL", "MSEA")
    # Without --controllers a campaign runs the paper's three.
    assert spec.campaign_controllers == ("IC", "SEA", "MSEA")
    # Without --duration an arm run keeps the scenario's 6 s (one human reach).
    assert spec.default_duration_s is None
    command = spec.reproduce_command("s.yaml", load_arm_scenario(), "IC", "out")
    assert command.startswith("msea-drake arm --scenario s.yaml --seed 0 --duration 6.0")


def test_default_spread_draws_valid_arm_scenarios_independent_of_the_count():
    base = load_arm_scenario()
    samples = draw_samples(base, DEFAULT_SPREAD, 5, campaign_seed=11)
    assert [s.index for s in samples] == list(range(5))
    for sample in samples:
        path = sample.scenario.scene.human_path
        assert 4.5 <= path.period_s <= 8.0
        assert 0.1 <= sample.scenario.msea.safe_energy_J <= 0.4
        assert sample.scenario.seed == sample.seed
    # Sample i depends on (seed, i) only, not on how many are drawn.
    assert draw_samples(base, DEFAULT_SPREAD, 2, campaign_seed=11)[1].values == samples[1].values


@pytest.mark.slow
def test_an_ic_strike_is_judged_against_the_region_it_hit():
    # IC meets the advancing hand at about 2.5 s (docs/arm.md).
    scenario = load_arm_scenario().with_values({"duration_s": 3.2})
    metrics = run_sample(scenario, "IC")
    assert metrics["violations"] == []
    contacts = metrics["contacts"]
    assert contacts, "IC is meant to strike the hand"
    limit = metrics["iso_transient_force_limit_N"]
    assert limit == min(item["transient_force_limit_N"] for item in contacts)
    assert limit in {body_region(name).transient_force_limit_N for name in ("hand", "forearm")}
    expected = all(item["peak_force_N"] <= item["transient_force_limit_N"] for item in contacts)
    assert metrics["iso_within_limit"] is expected


@pytest.mark.slow
def test_a_clamp_is_judged_against_the_quasi_static_limit():
    # IC presses the hand on the table with ~190 N (docs/arm.md): within the
    # hand's 280 N transient limit, above its 140 N quasi-static one, which
    # is the limit for a clamp (ISO/TS 15066).
    metrics = run_sample(load_arm_scenario("arm_clamp"), "IC")
    hand = body_region("hand")
    assert metrics["iso_limit_kind"] == "quasi_static"
    assert metrics["iso_force_limit_N"] == hand.quasi_static_force_limit_N
    assert metrics["iso_transient_force_limit_N"] == hand.transient_force_limit_N
    peak_N = max(item["peak_force_N"] for item in metrics["contacts"])
    assert hand.quasi_static_force_limit_N < peak_N <= hand.transient_force_limit_N
    assert metrics["iso_within_transient_limit"] is True
    assert metrics["iso_within_limit"] is False


def test_violations_name_the_limit_that_applied(tmp_path):
    from msea_drake.campaign.summary import violation_rows

    scenario = load_arm_scenario("arm_clamp")
    sample = draw_samples(scenario, DEFAULT_SPREAD, 1, campaign_seed=0)[0]
    row = {
        "sample": 0,
        "controller": "IC",
        "error": None,
        "violations": "[]",
        "peak_interaction_force_N": 190.0,
        "iso_within_limit": False,
        "iso_body_region": "hand",
        "iso_transient_force_limit_N": 280.0,
        "iso_force_limit_N": 140.0,
        "iso_limit_kind": "quasi_static",
    }
    found = violation_rows(pd.DataFrame([row]), [sample], tmp_path)
    assert [(item["name"], item["limit"]) for item in found] == [
        ("iso15066_quasi_static_force", 140.0)
    ]
    assert "hand quasi-static limit" in found[0]["message"]


def test_arm_run_violations_name_what_failed():
    scenario = load_arm_scenario()
    good = {"all_finite": True, "controller_ticks_per_step": 1.0002, "min_tank_energy_J": 0.5}
    assert arm_run_violations(scenario, "MSEA", good) == []
    bad = {"all_finite": False, "controller_ticks_per_step": 2.0, "min_tank_energy_J": 0.0}
    names = [item["name"] for item in arm_run_violations(scenario, "MSEA", bad)]
    assert names == ["finite", "one_tick_per_step", "tank_floor"]
    # IC and SEA have no tank.
    assert [v["name"] for v in arm_run_violations(scenario, "IC", bad)][-1] != "tank_floor"


def test_cli_arm_campaign_writes_every_output(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["campaign", "--scene", "arm", "--samples", "2", "--seed", "4", "--duration", "0.3"]
    assert main([*argv, "--serial", "--controllers", "MSEA", "--out", str(out)]) == 0
    assert "2/2 samples" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["campaign"]["scene"] == "arm"
    assert summary["campaign"]["controllers"] == ["MSEA"]
    frame = pd.read_parquet(out / "results.parquet")
    assert len(frame) == 2 and frame["error"].isna().all()
    assert (frame["sim_time_s"] > 0.29).all()
    assert (frame["violation_count"] == 0).all()
    for key in DEFAULT_SPREAD.parameters:
        assert key in frame.columns
    # No contact in 0.3 s: no ISO verdict rather than a vacuous True.
    assert frame["iso_within_limit"].isna().all()


@pytest.mark.slow
def test_cli_arm_campaign_summarises_iso_verdicts_per_region_hit(tmp_path, capsys):
    # Only the sensor noise is drawn, so the hand reaches in at 2.5 s as in
    # the default scenario and IC strikes it.
    vary = tmp_path / "vary.yaml"
    vary.write_text(
        "parameters:\n"
        "  sensor.noise_sigma_m: {distribution: uniform, low: 0.001, high: 0.003}\n"
        "extends_default: false\n"
    )
    out = tmp_path / "out"
    argv = ["campaign", "--scene", "arm", "--samples", "1", "--duration", "3.2", "--serial"]
    assert main([*argv, "--vary", str(vary), "--controllers", "IC", "--out", str(out)]) == 0
    frame = pd.read_parquet(out / "results.parquet")
    (row,) = frame.to_dict("records")
    assert row["iso_body_region"] in ("hand", "forearm")
    assert row["iso_within_limit"] is not None and row["contacts_count"] >= 1
    summary = json.loads((out / "summary.json").read_text())
    iso = summary["controllers"]["IC"]["iso15066"]
    assert iso["contacts"] == 1
    assert set(iso["by_region"]) == {row["iso_body_region"]}
    assert iso["fraction_within"] == float(row["iso_within_limit"])
