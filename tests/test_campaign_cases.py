"""Spreads with cases: the arm's hard-case spread, its draws and its per-case summary.

And the hard-case campaign's sample 37 (docs/campaigns.md, seed 1), the clamp
in which MSEA coasted into the hand at 198 N before Stage II's residual
braking, as a closed-loop regression test (``residual`` and ``sample_37``
in the names); and the whole-body sample 51 of issue 29's
150-sample campaign (seed 10), where MSEA hit the chest beside the critical
part harder than IC before the neighbour guard.
"""

import functools
import json
import math

import numpy as np
import pandas as pd
import pytest

from msea_drake.campaign.sampling import (
    draw_sample,
    draw_samples,
    load_case_bases,
    load_spread,
)
from msea_drake.campaign.summary import case_summary, case_table_markdown, results_frame
from msea_drake.cli import main
from msea_drake.core.spread import Spread, spread_from_data
from msea_drake.scenes.arm.campaign import HARD_CASES_SPREAD, case_figures
from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm
from msea_drake.scenes.arm.job import arm_metrics
from msea_drake.scenes.arm.scenario import load_arm_scenario
from msea_drake.scenes.registry import get_scene, scene_spread

#: The case file each case must keep (a drawn key may not turn one into another).
CASE_OF = {
    "transient": "transient",
    "whole_body": "transient",
    "clamp": "clamp",
    "push": "push",
    "hover": "hover",
}


@pytest.fixture(scope="module")
def hard_samples():
    bases = load_case_bases(HARD_CASES_SPREAD, load_arm_scenario)
    # 30 samples: 6 of each case (case_draw: cycle).
    return bases, draw_samples(bases, HARD_CASES_SPREAD, 30, campaign_seed=3)


def test_the_case_draw_cycles_through_valid_case_scenarios(hard_samples):
    bases, samples = hard_samples
    assert list(HARD_CASES_SPREAD.cases) == list(CASE_OF)
    assert [sample.case for sample in samples] == [list(CASE_OF)[i % 5] for i in range(30)]
    for sample in samples:
        assert sample.scenario.case == CASE_OF[sample.case]
        # The case's own file sets the duration (clamp 2.5 s, push 1.9 s, ...).
        assert sample.scenario.duration_s == bases[sample.case].duration_s
        assert set(sample.drawn_keys) == set(HARD_CASES_SPREAD.parameters_for(sample.case))
    # Sample i depends on (seed, i) only, not on how many are drawn.
    again = draw_sample(bases, HARD_CASES_SPREAD, 3, 17)
    assert again.values == samples[17].values and again.case == samples[17].case


def test_each_case_keeps_its_invariants(hard_samples):
    bases, samples = hard_samples
    for sample in samples:
        scenario, base = sample.scenario, bases[sample.case]
        path = scenario.scene.human_path
        if sample.case == "clamp":
            # The hand stays lying on the table, fixed; the TCP comes down
            # onto it, on its top (within its half-length and radius / 2).
            parts = {part.name: part for part in scenario.scene.human_parts}
            assert parts == {part.name: part for part in base.scene.human_parts}
            assert all(part.rests_on_table and part.motion == "fixed" for part in parts.values())
            hand = parts["hand"]
            x, y, z = scenario.reference.center_m
            assert abs(x - hand.position_m[0]) <= hand.length_m / 2.0
            assert abs(y - hand.position_m[1]) <= hand.radius_m / 2.0
            # It ends at the table top (z = 0), below the hand's top, and holds.
            bottom_m = z - scenario.reference.amplitude_m[2]
            assert bottom_m < hand.position_m[2] + hand.radius_m
            assert scenario.reference.hold_after_s == base.reference.hold_after_s
        elif sample.case == "push":
            # The hand drives in across the still TCP at 0.5-1.0 m/s (peak).
            reference_y = scenario.reference.center_m[1]
            extended, retracted = path.hand_extended_position_m, path.hand_retracted_position_m
            assert extended[1] < reference_y < retracted[1]
            assert np.allclose(scenario.reference.amplitude_m, 0.0)
            stroke_m = np.linalg.norm(
                np.subtract(path.hand_extended_position_m, path.hand_retracted_position_m)
            )
            assert 0.5 <= math.pi * stroke_m / path.period_s <= 1.0
            # The person sets the motion: a hold stiffer than IC's k along u.
            hold = scenario.scene.human_hold_stiffness_N_per_m
            assert hold >= 2.5 * scenario.ic.stiffness_N_per_m
        elif sample.case == "hover":
            # Never nearer the sweep than the case file's hover.
            closest_x = base.scene.human_path.hand_extended_position_m[0]
            assert path.hand_extended_position_m[0] >= closest_x
            assert scenario.reference == base.reference
        elif sample.case == "whole_body":
            regions = {part.region for part in scenario.scene.human_parts}
            assert {"chest", "skull", "abdomen"} <= regions
        else:
            assert scenario.reference == base.reference
            assert not scenario.scene.human_parts


def test_case_spreads_are_validated_and_read_back(tmp_path):
    data = HARD_CASES_SPREAD.to_data()
    assert spread_from_data(data) == HARD_CASES_SPREAD
    shared = {"msea.safe_energy_J": {"distribution": "uniform", "low": 0.1, "high": 0.2}}
    overlap = {
        "parameters": shared,
        "cases": {"a": {"scenario": "arm.yaml", "parameters": shared}},
    }
    with pytest.raises(ValueError, match=r"cases.a.parameters: \['msea.safe_energy_J'\]"):
        spread_from_data(overlap)
    with pytest.raises(ValueError, match="case_draw = 'sorted' is not allowed"):
        spread_from_data({"cases": {"a": {"scenario": "arm.yaml"}}, "case_draw": "sorted"})
    with pytest.raises(ValueError, match=r"spread.cases.a: unknown keys \['scene'\]"):
        spread_from_data({"cases": {"a": {"scenario": "arm.yaml", "scene": 1}}})
    with pytest.raises(ValueError, match=r"weight = -1\.0 is out of range"):
        spread_from_data({"cases": {"a": {"scenario": "arm.yaml", "weight": -1}}})
    # A cased spread needs one base per case.
    with pytest.raises(ValueError, match="needs its base scenario"):
        draw_sample(load_arm_scenario(), HARD_CASES_SPREAD, 0, 0)
    # A case's scenario file is found beside the spread file; a name stays a name.
    (tmp_path / "mine.yaml").write_text("extends: arm.yaml\nname: mine\n")
    vary = tmp_path / "vary.yaml"
    vary.write_text(
        "cases:\n  mine: {scenario: mine.yaml}\n  push: {scenario: arm_push.yaml, weight: 0}\n"
    )
    spread = load_spread(vary)
    assert spread.cases["mine"].scenario == str((tmp_path / "mine.yaml").resolve())
    assert spread.cases["push"].scenario == "arm_push.yaml"
    bases = load_case_bases(spread, load_arm_scenario, duration_s=0.5)
    assert bases["mine"].name == "mine" and bases["push"].duration_s == 0.5
    # case_draw random: by weight, so a case of weight 0 is never drawn.
    assert {draw_sample(bases, spread, 0, i).case for i in range(20)} == {"mine"}


def test_the_default_arm_spread_has_no_cases_and_hard_cases_is_named():
    spec = get_scene("arm")
    assert scene_spread(spec, None) is spec.default_spread
    assert not spec.default_spread.cases
    assert scene_spread(spec, "hard_cases") is HARD_CASES_SPREAD
    with pytest.raises(ValueError, match=r"--spread 'hard' is not available .* \['default'"):
        scene_spread(spec, "hard")
    # A spread without cases draws exactly as before: no case, no extra draw.
    plain = Spread(parameters=dict(spec.default_spread.parameters))
    assert draw_sample(load_arm_scenario(), plain, 5, 2).case is None


def test_the_cli_refuses_mixing_spreads_and_a_base_scenario_with_cases(tmp_path, capsys):
    argv = ["campaign", "--scene", "arm", "--samples", "1", "--serial", "--out", str(tmp_path)]
    assert main([*argv, "--spread", "hard_cases", "--scenario", "arm.yaml"]) == 2
    assert "--scenario is not allowed with a spread that has cases" in capsys.readouterr().err
    assert main([*argv, "--spread", "hard_cases", "--vary", str(tmp_path / "x.yaml")]) == 2
    assert "--spread and --vary are exclusive" in capsys.readouterr().err
    assert main(["campaign", "--scene", "arm", "--spread", "hard_cases", "--show-spread"]) == 0
    assert "case_draw: cycle" in capsys.readouterr().out


def _row(sample, case, controller, peak, contacts, within, energy, rmse, error=None):
    return {
        "sample": sample,
        "controller": controller,
        "seed": 0,
        "refused_draws": 0,
        "error": error,
        "error_message": None,
        "reproduce": None,
        "case": case,
        "peak_interaction_force_N": peak,
        "contacts_count": contacts,
        "contacts_within_applicable_limit": within,
        "robot_energy_stage3_over_safe": energy,
        "tracking_rmse_free_m": rmse,
        "violation_count": 0,
        "violations": "[]",
    }


def test_case_summary_aggregates_synthetic_rows():
    rows = []
    # Case "a": 10 samples; IC peaks i N, MSEA i / 2 N except sample 9 (above
    # IC's); one MSEA contact of sample 3 breaks its limit.
    for i in range(10):
        rows.append(_row(i, "a", "IC", float(i), int(i > 0), int(i > 0), None, 0.02))
        peak = 12.0 if i == 9 else i / 2.0
        within = 0 if i == 3 else int(i > 0)
        energy = 0.5 + 0.1 * i
        rows.append(_row(i, "a", "MSEA", peak, int(i > 0), within, energy, 0.01 * (1 + i % 3)))
    # Case "b": one sample with a failed MSEA run, and no IC on sample 11.
    rows.append(_row(10, "b", "IC", 5.0, 2, 1, None, 0.04))
    rows.append(_row(10, "b", "MSEA", None, None, None, None, None, error="Traceback"))
    rows.append(_row(11, "b", "MSEA", 3.0, 1, 1, 2.0, 0.05))
    cases = case_summary(results_frame(rows), ["IC", "MSEA"])
    ic, msea = cases["a"]["IC"], cases["a"]["MSEA"]
    assert (ic["runs"], ic["runs_with_contact"], ic["contacts"], ic["contacts_within_limit"]) == (
        10,
        9,
        9,
        9,
    )
    # p95 of 0..9 N, linear between the 9th and 10th values: 8 + 0.55 N.
    assert ic["peak_force_N"] == pytest.approx({"count": 10, "median": 4.5, "p95": 8.55, "max": 9})
    assert msea["contacts_within_limit"] == 8 and msea["contacts"] == 9
    peaks = [i / 2.0 for i in range(9)] + [12.0]
    assert msea["peak_force_N"]["median"] == pytest.approx(np.median(peaks))
    assert msea["peak_force_N"]["p95"] == pytest.approx(np.percentile(peaks, 95))
    assert msea["peak_force_above_ic"] == 1
    energy = msea["robot_energy_stage3_over_safe"]
    assert energy["count"] == 10 and energy["above_bound"] == 4  # 1.1, 1.2, 1.3, 1.4 > 1.05
    assert energy["max"] == pytest.approx(1.4)
    ratios = [(1 + i % 3) / 2.0 for i in range(10)]
    assert msea["free_rmse_over_ic"]["median"] == pytest.approx(np.median(ratios))
    assert msea["free_rmse_over_ic"]["p95"] == pytest.approx(np.percentile(ratios, 95))
    assert ic["free_rmse_over_ic"]["median"] == 1.0
    # Case b: the failed run counts as a run, not ok; sample 11 has no IC ratio.
    b = cases["b"]["MSEA"]
    assert (b["runs"], b["ok"], b["runs_with_contact"]) == (2, 1, 1)
    assert b["free_rmse_over_ic"]["count"] == 0 and b["free_rmse_over_ic"]["median"] is None
    assert b["robot_energy_stage3_over_safe"]["above_bound"] == 1
    table = case_table_markdown(cases)
    assert "| a | MSEA | 9 / 10 |" in table and "| 8 / 9 |" in table
    # No case column: no per-case summary.
    assert case_summary(results_frame([{**rows[0], "case": None} | {}])) == {}


def test_case_figures_pick_the_worst_contact_against_its_applicable_limit():
    scenario = load_arm_scenario().with_values({"msea.safe_energy_J": 0.25})
    contacts = [
        {
            "obstacle": "hand",
            "body_region": "hand",
            "peak_force_N": 150.0,
            "applicable_force_limit_N": 280.0,
            "respects_applicable_limit": True,
            "clamped": False,
            "closing_speed_m_per_s": 0.4,
            "stage_at_touch": "II",
            "start_s": 2.0,
        },
        {
            "obstacle": "forearm",
            "body_region": "forearm",
            "peak_force_N": 100.0,
            "applicable_force_limit_N": 80.0,
            "respects_applicable_limit": False,
            "clamped": True,
            "closing_speed_m_per_s": 0.1,
            "stage_at_touch": "III",
            "start_s": 3.0,
        },
    ]
    metrics = {
        "contacts": contacts,
        "robot_energy_stage3_J": 0.3,
        "stage_intervals": [{"stage": "I"}, {"stage": "II"}, {"stage": "III"}],
    }
    figures = case_figures(scenario, metrics)
    assert figures["contacts_within_applicable_limit"] == 1
    assert figures["worst_contact_obstacle"] == "forearm"  # 1.25 x its limit, the hand 0.54 x
    assert figures["worst_contact_clamped"] is True
    assert figures["robot_energy_stage3_over_safe"] == pytest.approx(1.2)
    assert figures["stage_sequence"] == "I-II-III"
    empty = case_figures(scenario, {"contacts": [], "robot_energy_stage3_J": None})
    assert empty["worst_contact_obstacle"] is None and empty["stage_sequence"] is None
    assert empty["robot_energy_stage3_over_safe"] is None


def test_one_short_sample_per_case_runs_end_to_end(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["campaign", "--scene", "arm", "--spread", "hard_cases", "--samples", "5"]
    argv += ["--duration", "0.2", "--serial", "--controllers", "IC,MSEA", "--no-progress"]
    assert main([*argv, "--out", str(out)]) == 0
    assert "| clamp | MSEA |" in capsys.readouterr().out
    frame = pd.read_parquet(out / "results.parquet")
    assert list(frame["case"][::2]) == list(CASE_OF) and frame["error"].isna().all()
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["cases"]) == list(CASE_OF)
    assert all(set(entry) == {"IC", "MSEA"} for entry in summary["cases"].values())
    assert summary["campaign"]["duration_s"] == dict.fromkeys(CASE_OF, 0.2)
    assert "--spread hard_cases" in summary["campaign"]["command"]


#: The hard-case campaign of docs/campaigns.md: ``--spread hard_cases --seed 1``.
HARD_CASES_CAMPAIGN_SEED = 1


def test_a_campaign_redraws_a_sample_that_the_arm_checks_refuse():
    """Seed 1's whole-body sample 21 puts the reference out of the Panda's reach.

    Drawn by the validation alone (as campaigns did before) it is a scenario
    that ``msea-drake arm`` refuses; the campaign passes the scene's checks,
    so the sample is drawn again from its own generator (same case) until
    one passes, and the refusal is counted and kept.
    """
    spec = get_scene("arm")
    bases = load_case_bases(HARD_CASES_SPREAD, load_arm_scenario)
    unchecked = draw_sample(bases, HARD_CASES_SPREAD, HARD_CASES_CAMPAIGN_SEED, 21)
    with pytest.raises(ValueError, match="must be reachable"):
        spec.check_sample(unchecked.scenario)
    checked = draw_sample(bases, HARD_CASES_SPREAD, HARD_CASES_CAMPAIGN_SEED, 21, spec.check_sample)
    spec.check_sample(checked.scenario)  # passes
    assert checked.case == unchecked.case == "whole_body"
    assert checked.refused_draws >= unchecked.refused_draws + 1
    assert "must be reachable" in checked.refusal
    assert checked.values != unchecked.values
    # The seed (sensor noise) is the sample's, whatever was redrawn.
    assert checked.seed == unchecked.seed
    # A sample that passes is not redrawn: the checks change nothing else.
    first = draw_sample(bases, HARD_CASES_SPREAD, HARD_CASES_CAMPAIGN_SEED, 20)
    again = draw_sample(bases, HARD_CASES_SPREAD, HARD_CASES_CAMPAIGN_SEED, 20, spec.check_sample)
    assert again.values == first.values and again.refused_draws == first.refused_draws


@functools.cache
def _residual_sample_37_msea():
    """MSEA on the hard-case campaign's sample 37, as the campaign runs it (2.5 s, ~6 s)."""
    bases = load_case_bases(HARD_CASES_SPREAD, load_arm_scenario)
    sample = draw_sample(bases, HARD_CASES_SPREAD, HARD_CASES_CAMPAIGN_SEED, 37)
    scenario = sample.scenario
    model = scenario.scene.contact_model
    built = build_arm_diagram(scenario, "MSEA", contact_model=model)
    log = simulate_arm(built)
    return sample, log, arm_metrics(built, log, model)


@pytest.mark.slow
def test_residual_braking_sample_37_touches_the_clamped_hand_at_e_safe():
    """Sample 37: the clamp, the file's landing point, T_s = 24 ms, E_SAFE = 0.133 J.

    Before Stage II's residual braking its profile ended with the robot at
    2-4 E_SAFE, F = 0 along u, and the arm touched the hand at 0.46 m/s:
    198.0 N, over the hand's 140 N quasi-static limit (and IC's 175 N).
    Now every touch carries at most E_SAFE along u, the peak is 41.6 N and
    Stage III holds E_SAFE.
    """
    sample, log, metrics = _residual_sample_37_msea()
    assert sample.case == "clamp"
    scenario = sample.scenario
    safe_J = scenario.msea.safe_energy_J
    assert safe_J == pytest.approx(0.1326, abs=1e-4)
    assert scenario.estimator.sample_period_s == pytest.approx(0.0241, abs=1e-4)
    assert not log.fault_latched and metrics["all_finite"]
    contacts = metrics["contacts"]
    assert contacts and all(item["clamped"] for item in contacts)
    for item in contacts:
        assert item["stage_at_touch"] in ("II", "III"), item
        energy_J = 0.5 * item["effective_mass_at_contact_kg"] * item["closing_speed_m_per_s"] ** 2
        assert energy_J <= safe_J, item
        assert item["respects_applicable_limit"], item
    assert metrics["peak_interaction_force_N"] <= 140.0
    assert metrics["max_energy_stage3_J"] <= safe_J + 1e-9
    assert metrics["stage_intervals"][1]["stage"] == "II"


def _energy_above_safe_episodes(log, safe_energy_J):
    """(first, end) ticks of each stretch of Stage II without contact in
    which the energy along u toward the person rose above 1.05 E_SAFE from
    at most that (end: the first tick after it)."""
    mass = log.task["effective_mass_kg"]
    speed = log.task["approach_speed_m_per_s"]
    over = (0.5 * mass * speed**2 > 1.05 * safe_energy_J) & (speed > 0.0)
    stage2 = (np.rint(log.telemetry["applied_stage"]) == 2) & (log.contact_force_N == 0.0)
    episodes = []
    tick = 1
    while tick < over.size:
        if over[tick] and stage2[tick] and stage2[tick - 1] and not over[tick - 1]:
            end = tick
            while end < over.size and over[end] and stage2[end]:
                end += 1
            episodes.append((tick, end))
            tick = end
        tick += 1
    return episodes


@pytest.mark.slow
def test_residual_braking_sample_37_sheds_energy_above_e_safe_at_the_laws_rate():
    """Within Stage II, each rise above E_SAFE is braked away as the law plans it.

    On sample 37 the critical obstacle flips between the hand and the
    forearm beside it (at 0.61-0.63 s and 0.69-0.70 s): back on the hand's
    axis the robot closes in at 2.5-3.4 E_SAFE with D <= 0 (the metric's
    room is gone). That is the moment the arm coasted into the hand before
    the fix. The residual braking (``laws.residual_braking_damping_N_s_per_m``)
    decelerates at a = (v^2 - v_t^2) / (2 D), at most F_m,u / m_u (all of
    it for D <= 0), toward v_t = min(v_s, v_c), v_s = sqrt(2 E_SAFE / m_u)
    and v_c arm.yaml's contact speed limit: the excess over E_SAFE is gone
    after (v_0 - v_s) / a, from m_u, v_0, D and F_m,u on the episode's
    first tick on its axis. Measured 8 and 5 ticks against 5.7 and 3.6 ms
    planned (9 and 6 ticks against 7.2 and 4.9 ms before the speed limit): a
    tick for the force of a tick to act (zero-order hold), one for the
    logged state after it, and m_u and F_m,u change while the closest point
    slides; 3 ticks are allowed. Half that damping took 15 and 10 ticks;
    without it the excess lasts until the touch (198 N).
    """
    sample, log, _ = _residual_sample_37_msea()
    safe_J = sample.scenario.msea.safe_energy_J
    period_s = float(log.time_s[1] - log.time_s[0])
    episodes = _energy_above_safe_episodes(log, safe_J)
    assert len(episodes) >= 2, episodes  # the two flips back onto the hand
    stage2 = (np.rint(log.telemetry["applied_stage"]) == 2) & (log.contact_force_N == 0.0)
    critical = np.rint(log.task["critical_obstacle"])
    for first, end in episodes:
        # The plan is made from the episode's axis: where the critical part
        # changes within the episode (since the contact speed limit the
        # second one starts on the forearm's axis for one tick, then the
        # hand's), from the last change on.
        changes = [k for k in range(first + 1, end) if critical[k] != critical[k - 1]]
        first = changes[-1] if changes else first
        mass = log.task["effective_mass_kg"][first]
        speed = log.task["approach_speed_m_per_s"][first]
        room_m = log.metric["available_distance_m"][first]
        max_deceleration = log.task["max_force_N"][first] / mass
        safe_speed = math.sqrt(2.0 * safe_J / mass)
        # The law brakes toward the lesser of v_s and the contact speed limit.
        limit = sample.scenario.msea.contact_speed_limit_m_per_s
        target_speed = safe_speed if limit is None else min(safe_speed, limit)
        deceleration = max_deceleration
        if room_m > 0.0:
            deceleration = min((speed**2 - target_speed**2) / (2.0 * room_m), max_deceleration)
        planned_s = (speed - safe_speed) / deceleration
        at = f"{log.time_s[first]:.3f} s"
        # Back at E_SAFE in Stage II, before any touch: no coasting in.
        assert end < stage2.size and stage2[end], at
        assert (end - first) * period_s <= planned_s + 3 * period_s + 1e-9, (
            at,
            end - first,
            planned_s,
        )


#: The 150-sample hard-case campaign of issue 29: ``--spread hard_cases
#: --samples 150 --seed 10``, whose whole-body samples 51 and 11 had MSEA
#: hitting harder than IC (123.0 N against 45.0 N, 94.2 against 42.4).
WHOLE_BODY_CAMPAIGN_SEED = 10


@functools.cache
def _whole_body_sample(index: int, controller: str):
    """One controller on a whole-body sample of that campaign, as it runs it (~20 s)."""
    bases = load_case_bases(HARD_CASES_SPREAD, load_arm_scenario)
    sample = draw_sample(bases, HARD_CASES_SPREAD, WHOLE_BODY_CAMPAIGN_SEED, index)
    scenario = sample.scenario
    model = scenario.scene.contact_model
    built = build_arm_diagram(scenario, controller, contact_model=model)
    log = simulate_arm(built)
    return sample, arm_metrics(built, log, model)


@pytest.mark.slow
@pytest.mark.parametrize("index", [51])
def test_whole_body_sample_51_msea_below_ic_with_the_neighbour_guard(index):
    """The mechanism: another part than the critical one was hit.

    Without the neighbour guard (docs/interpretation.md, "Several parts in
    reach"), at this commit, MSEA peaked at 74.3 N against IC's 45.0 N on
    sample 51 and at 59.7 against 42.4 on sample 11: the law along the
    critical part's u drove the arm into the chest beside it. With it,
    25.9 N and 24.1 N (0.58 and 0.57 x IC's): asserted with room on sample 51
    (sample 11 behaves alike and is left out to keep the suite short), MSEA
    at most 3/4 of IC's peak, the guard seen acting, and Stage III within
    eq. (20)'s E_SAFE.
    """
    sample, ic = _whole_body_sample(index, "IC")
    _, msea = _whole_body_sample(index, "MSEA")
    assert sample.case == "whole_body"
    assert ic["peak_interaction_force_N"] > 40.0  # the case still hits under IC
    assert msea["peak_interaction_force_N"] <= 0.75 * ic["peak_interaction_force_N"]
    assert msea["neighbour_guard_time_s"] > 0.0
    assert ic["neighbour_guard_time_s"] == 0.0  # the baseline runs without it
    safe_J = sample.scenario.msea.safe_energy_J
    assert msea["max_energy_stage3_J"] <= 1.05 * safe_J
    assert msea["all_finite"] and not msea["fault_latched"]
