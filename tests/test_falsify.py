"""``msea-drake falsify`` (msea_drake.campaign.falsify): output, reproduction, resume, bad input.

On the slider, whose runs take about a second: a small budget is enough to
check that the search writes what it promises, that its worst scenario
reruns to the same value through ``msea-drake paper``, that ``--resume``
continues without recomputing and that bad input leaves the study alone.
"""

import json
import types

import pytest

from msea_drake.campaign.falsify import OBJECTIVES, PEAK_FLOOR_N, run_falsify
from msea_drake.cli import EXIT_BAD_INPUT, main
from msea_drake.scenes.registry import get_scene

DURATION_S = "2.0"


def _falsify(out, *extra, objective: str = "peak_over_ic", budget: str = "6") -> int:
    return main(
        [
            "falsify",
            "--scene",
            "slider",
            "--objective",
            objective,
            "--budget",
            budget,
            "--seed",
            "3",
            "--duration",
            DURATION_S,
            "--serial",
            "--no-progress",
            "--out",
            str(out),
            *extra,
        ]
    )


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("falsify")
    assert _falsify(out) == 0
    return out, json.loads((out / "falsify.json").read_text())


def test_the_search_writes_its_results_worst_first(study):
    out, result = study
    assert result["objective"] == "peak_over_ic"
    assert result["formula"] == OBJECTIVES["peak_over_ic"].formula
    assert result["evaluations"] == 6 and result["sampler"] == "tpe" and result["seed"] == 3
    worst = result["worst"]
    assert len(worst) == 5
    values = [entry["value"] for entry in worst]
    assert values == sorted(values, reverse=True)
    for entry in worst:
        assert (out / entry["scenario_file"]).exists()
        extras = entry["extras"]
        # The floor: a ratio only where IC's peak is at least PEAK_FLOOR_N.
        if extras["ic_peak_N"] < PEAK_FLOOR_N:
            assert entry["value"] == 0.0
        else:
            assert entry["value"] == pytest.approx(extras["msea_peak_N"] / extras["ic_peak_N"])
    baseline = result["random_baseline"]
    assert baseline["evaluations"] == 6 and baseline["worst_value"] is not None
    assert (out / "convergence.png").stat().st_size > 0


def test_the_worst_scenario_reruns_to_the_same_value(study, tmp_path):
    out, result = study
    worst = result["worst"][0]
    assert worst["value"] > 0.0, "the budget must find a contact on the slider"
    rerun = tmp_path / "rerun"
    code = main(
        [
            "paper",
            "--scenario",
            str(out / worst["scenario_file"]),
            "--controllers",
            "IC,MSEA",
            "--no-replay",
            "--no-figures",
            "--out",
            str(rerun),
        ]
    )
    assert code == 0
    controllers = json.loads((rerun / "summary.json").read_text())["controllers"]
    ratio = (
        controllers["MSEA"]["peak_interaction_force_N"]
        / controllers["IC"]["peak_interaction_force_N"]
    )
    assert ratio == pytest.approx(worst["value"], rel=1e-6)


def _counted_slider_search(out_dir, calls: list, *, seed: int, check_sample=None) -> dict:
    """``run_falsify``'s arguments on the slider, every run appended to ``calls``."""
    scene = get_scene("slider")

    def counted(scenario, controller):
        calls.append((scenario, controller))
        return scene.run_sample(scenario, controller)

    spec = types.SimpleNamespace(name=scene.name, run_sample=counted, check_sample=check_sample)
    return dict(
        scene_spec=spec,
        base=scene.load_scenario(None).with_values({"duration_s": float(DURATION_S)}),
        spread=scene.default_spread,
        objective="stage3_energy_over_safe",
        seed=seed,
        out_dir=out_dir,
        random_baseline=False,
        progress=None,
    )


def test_resume_continues_the_study_and_recomputes_nothing(tmp_path):
    calls = []
    arguments = _counted_slider_search(tmp_path, calls, seed=5)
    first = run_falsify(budget=2, **arguments)
    assert len(calls) == 4  # IC and MSEA per evaluation
    second = run_falsify(budget=4, resume=True, **arguments)
    assert len(calls) == 8  # only the two new evaluations ran
    assert second["evaluations"] == 4
    first_values = sorted(entry["value"] for entry in first["worst"])
    second_values = [entry["value"] for entry in second["worst"]]
    for value in first_values:
        assert value in second_values


def test_bad_input_is_one_line_with_exit_2_and_leaves_the_study(study, capsys):
    out, _ = study
    journal = (out / "study.journal").read_bytes()
    for extra, expected in (
        (["--objective", "nope"], "--objective 'nope' is not allowed"),
        (["--budget", "0"], "--budget = 0 is out of range"),
        (["--resume", "--objective", "rmse_over_ic"], "holds a study of another"),
        ([], "already holds a study"),
        (
            ["--objective", "near_energy_over_ic"],
            "--objective 'near_energy_over_ic' is not allowed on --scene slider",
        ),
    ):
        capsys.readouterr()
        assert _falsify(out, *extra) == EXIT_BAD_INPUT
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and expected in err, err
    assert (out / "study.journal").read_bytes() == journal


def test_the_stage2_time_and_near_energy_objectives_read_their_figures():
    stage2 = OBJECTIVES["stage2_time_s"].value
    metrics = {
        "IC": {"max_energy_J": 4.0},
        "MSEA": {
            "stage_time_s": {"I": 4.0, "II": 1.25, "III": 0.5},
            "stage_switches": 6,
            "stage1_near_energy_toward_J": 1.0,
        },
    }
    assert stage2(metrics, None) == (1.25, {"stage_switches": 6})
    near = OBJECTIVES["near_energy_over_ic"].value
    assert near(metrics, None)[0] == pytest.approx(0.25)
    # Against a spring that holds almost nothing the ratio is not counted.
    metrics["IC"]["max_energy_J"] = 0.001
    assert near(metrics, None)[0] == 0.0
    assert OBJECTIVES["near_energy_over_ic"].scenes == ("arm",)


def test_several_objectives_give_the_pareto_set(tmp_path, capsys):
    out = tmp_path / "pareto"
    code = _falsify(
        out, "--objective", "stage2_time_s", objective="peak_over_ic,rmse_over_ic", budget="4"
    )
    assert code == 0, capsys.readouterr().err
    result = json.loads((out / "falsify.json").read_text())
    names = ["peak_over_ic", "rmse_over_ic", "stage2_time_s"]
    assert result["objectives"] == names
    assert set(result["formulas"]) == set(names)
    assert result["evaluations"] == 4
    pareto = result["pareto"]
    assert pareto and all((out / entry["scenario_file"]).is_file() for entry in pareto)
    # The set is non-dominated: no entry is at least as bad everywhere and
    # worse somewhere than another.
    for a in pareto:
        for b in pareto:
            if a is b:
                continue
            worse_or_equal = all(a["values"][n] <= b["values"][n] for n in names)
            assert not (worse_or_equal and any(a["values"][n] < b["values"][n] for n in names))
    # Each objective's worst is at least every Pareto member's value for it.
    for name in names:
        worst = result["worst_by_objective"][name]
        assert (out / worst["scenario_file"]).is_file()
        assert all(worst["values"][name] >= entry["values"][name] for entry in pareto)
    assert set(result["random_baseline"]["worst_values"]) == set(names)
    assert result["random_baseline"]["evaluations"] == 4
    assert "Pareto set of" in capsys.readouterr().out


def test_cmaes_with_several_objectives_is_refused(tmp_path, capsys):
    code = _falsify(
        tmp_path / "cma", "--sampler", "cmaes", objective="peak_over_ic,rmse_over_ic", budget="2"
    )
    assert code == EXIT_BAD_INPUT
    assert "--sampler cmaes is not allowed with several objectives" in capsys.readouterr().err
    assert not (tmp_path / "cma" / "study.journal").exists()


def test_a_spread_with_cases_is_searched_one_case_at_a_time(tmp_path, capsys):
    vary = tmp_path / "cases.yaml"
    vary.write_text(
        "parameters:\n"
        "  msea.safe_energy_J: {distribution: uniform, low: 0.5, high: 1.0}\n"
        "cases:\n"
        "  low: {scenario: paper.yaml,"
        " parameters: {ic.stiffness_N_per_m: {distribution: uniform, low: 80, high: 120}}}\n"
        "  high: {scenario: paper.yaml,"
        " parameters: {ic.stiffness_N_per_m: {distribution: uniform, low: 150, high: 200}}}\n"
    )

    def falsify(out, *extra):
        return _falsify(out, "--vary", str(vary), "--no-random-baseline", *extra, budget="2")

    # Without a case: one line naming the cases, exit 2, no study.
    assert falsify(tmp_path / "none") == EXIT_BAD_INPUT
    assert "one of low, high" in capsys.readouterr().err
    assert not (tmp_path / "none" / "study.journal").exists()
    out = tmp_path / "high"
    assert falsify(out, "--case", "high") == 0
    result = json.loads((out / "falsify.json").read_text())
    assert result["case"] == "high"
    for entry in result["worst"]:
        assert entry["case"] == "high"
        # The case's own parameter and the shared one are searched, in their bounds.
        assert 150.0 <= entry["params"]["ic.stiffness_N_per_m"] <= 200.0
        assert 0.5 <= entry["params"]["msea.safe_energy_J"] <= 1.0


def test_a_trial_the_scenes_checks_refuse_is_not_counted(tmp_path):
    """The arm's pre-run checks (CampaignSpec.check_sample) reach the search.

    A searched scenario that the scene's job would refuse (on the arm, an
    unreachable reference) is not a finding: its trial runs nothing, the
    budget counts only checked trials, and so every worst file reruns with
    the job.
    """
    from msea_drake.config import ScenarioError

    assert get_scene("arm").check_sample is not None
    checked, calls = [], []

    def check(scenario):
        checked.append(scenario)
        if len(checked) % 2 == 0:
            raise ScenarioError("reference", "every second draw", "a stand-in refusal")

    arguments = _counted_slider_search(tmp_path, calls, seed=2, check_sample=check)
    result = run_falsify(budget=3, **arguments)
    ran = [scenario for scenario, _ in calls]
    assert result["evaluations"] == 3
    assert result["refused"] == 2  # draws 2 and 4 of 5
    assert len(checked) == 5
    assert len(ran) == 2 * 3  # IC and MSEA of the three checked draws only
    assert all(scenario in checked[0::2] for scenario in ran)
    # Told as harmless (value 0, complete), so a sampler learns to leave the
    # region; TPE ignores failed trials and kept asking there.
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    storage = JournalStorage(JournalFileBackend(str(tmp_path / "study.journal")))
    trials = optuna.load_study(study_name="falsify", storage=storage).trials
    refused = [trial for trial in trials if "refusal" in trial.user_attrs]
    assert len(refused) == 2
    assert all(trial.state == optuna.trial.TrialState.COMPLETE for trial in refused)
    assert all(trial.value == 0.0 for trial in refused)
    assert len(result["worst"]) == 3  # the evaluated trials only


def test_vector_choices_are_searched_as_their_json_text():
    """optuna stores plain choices only: a vector one is its JSON text, decoded back."""
    import functools
    import warnings

    from msea_drake.campaign.falsify import optuna_distributions, trial_scenario
    from msea_drake.campaign.sampling import load_case_bases
    from msea_drake.scenes.arm.campaign import HARD_CASES_SPREAD
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # optuna's "Choices for a categorical ..." warning
        distributions = optuna_distributions(HARD_CASES_SPREAD, "whole_body")
    choices = {key: d.choices for key, d in distributions.items() if hasattr(d, "choices")}
    vectors = [key for key, c in choices.items() if any(str(x).startswith("[") for x in c)]
    assert vectors  # the sweep's amplitude and centre choices
    params = {key: d.choices[-1] if key in choices else d.low for key, d in distributions.items()}
    base = load_case_bases(HARD_CASES_SPREAD, load_arm_scenario)["whole_body"]
    scenario = trial_scenario(base, HARD_CASES_SPREAD, params, 0, 0)
    for key in vectors:
        value = functools.reduce(getattr, key.split("."), scenario)
        assert [float(x) for x in value] == json.loads(params[key])
