"""Campaigns that survive: resume, one-line stops, error rows, --vary errors, validation.

In-process and fast: a registered stand-in scene whose runs take no time
(the real scene on a real Dask cluster is tests/test_campaign_cluster.py).
"""

import json
import os
import signal

import pandas as pd
import pytest

from msea_drake.campaign.engine import error_message
from msea_drake.cli import main
from msea_drake.core.spread import Choice, Spread, Uniform
from msea_drake.scenes import registry
from msea_drake.scenes.slider.scenario import Scenario

CONTROLLERS = ("IC", "SEA", "MSEA")
#: What the stand-in scene does at its Nth run (set by each test).
ACTIONS = {}
CALLS = []

DRAKE_ERROR = """Traceback (most recent call last):
  File "engine.py", line 93, in run_one
    metrics = dict(run_sample(scenario, controller))
  File "world.py", line 605, in <listcomp>
    parser.AddModelsFromString(obstacle_urdf_text(config, urdf_directory, index=i), "urdf")[0]
RuntimeError: Spatial inertia fails SpatialInertia::IsPhysicallyValid().
 mass = 9.999999999999999e+299
 Center of mass = [0  0  0]
 Principal moments of inertia about Bcm (center of mass) =
[inf  inf  inf]
"""


def stand_in_run_sample(scenario, controller_name):
    """Metrics from the scenario; ACTIONS[n] acts at the nth call (1-based)."""
    CALLS.append((scenario.seed, controller_name))
    action = ACTIONS.get(len(CALLS))
    if action is not None:
        action()
    if scenario.name == "boom" and controller_name == "SEA":
        raise RuntimeError(DRAKE_ERROR.split("RuntimeError: ", 1)[1])
    energy = scenario.msea.safe_energy_J
    return {
        "peak_interaction_force_N": {"IC": 300.0, "SEA": 200.0, "MSEA": 100.0 * energy}[
            controller_name
        ],
        "tracking_rmse_free_m": 0.1 * energy,
        "stage_time_s": {"I": energy, "II": 0.5} if controller_name == "MSEA" else None,
        "contact_intervals_s": [[0.5, 1.0]],
        "wall_time_s": float(len(CALLS)),  # a measurement: differs between runs
        "violations": [],
    }


SPREAD = Spread(
    {
        "name": Choice(("ok", "ok", "ok", "boom")),
        "msea.safe_energy_J": Uniform(0.5, 1.5),
        "obstacle.body_region": Choice(("hand", "chest")),
    }
)


@pytest.fixture(autouse=True)
def stand_in_scene():
    registry.register_scene(
        "stand_in",
        stand_in_run_sample,
        default_spread=SPREAD,
        load_scenario=lambda path: Scenario(),
        controllers=CONTROLLERS,
    )
    ACTIONS.clear()
    CALLS.clear()
    yield
    registry._SCENES.pop("stand_in", None)
    ACTIONS.clear()


def campaign(out, *extra, samples=10, seed=3):
    argv = ["campaign", "--scene", "stand_in", "--samples", str(samples), "--seed", str(seed)]
    return main([*argv, "--serial", "--no-progress", "--out", str(out), *extra])


def results(out):
    """results.parquet without the measured wall time, the folder's name replaced by OUT."""
    frame = pd.read_parquet(out / "results.parquet").drop(columns="wall_time_s")
    frame["reproduce"] = frame["reproduce"].str.replace(str(out), "OUT", regex=False)
    return frame


def stop_with(reason):
    def act():
        if reason == "SIGTERM":
            os.kill(os.getpid(), signal.SIGTERM)
        else:
            raise KeyboardInterrupt

    return act


@pytest.mark.parametrize(("reason", "code"), [("Ctrl-C", 130), ("SIGTERM", 143)])
def test_a_stopped_campaign_says_so_in_one_line_and_resumes_to_identical_results(
    tmp_path, capsys, reason, code
):
    assert campaign(tmp_path / "whole") == 0
    expected = results(tmp_path / "whole")
    assert len(expected) == 30 and expected["error"].notna().any()
    capsys.readouterr()

    CALLS.clear()
    ACTIONS[14] = stop_with(reason)  # during sample 4 (3 runs a sample)
    out = tmp_path / "stopped"
    assert campaign(out) == code
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"msea-drake campaign: stopped ({reason}) after 4/10 samples")
    # The finished samples were on disk before the stop was handled.
    stored = [json.loads(path.read_text()) for path in sorted((out / "parts").glob("*.json"))]
    assert sorted(item["sample"] for part in stored for item in part) == [0, 1, 2, 3]
    partial = json.loads((out / "summary.json").read_text())["campaign"]
    assert partial["interrupted"] and partial["stopped"] == reason

    CALLS.clear()
    ACTIONS.clear()
    assert campaign(out, "--resume") == 0
    assert len(CALLS) == 6 * 3  # only the 6 missing samples ran
    pd.testing.assert_frame_equal(results(out), expected)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["campaign"]["resumed_samples"] == 4 and not summary["campaign"]["interrupted"]

    # Resuming a finished campaign runs nothing and writes the same table.
    CALLS.clear()
    assert campaign(out, "--resume") == 0
    assert CALLS == []
    pd.testing.assert_frame_equal(results(out), expected)


def test_resume_refuses_a_folder_from_other_arguments_naming_the_argument(tmp_path, capsys):
    out = tmp_path / "out"
    ACTIONS[7] = stop_with("Ctrl-C")
    assert campaign(out) == 130
    capsys.readouterr()
    vary = tmp_path / "vary.yaml"
    vary.write_text("parameters:\n  msea.safe_energy_J: {distribution: uniform, low: 1, high: 2}\n")
    for extra, seed, named in (
        (("--resume",), 4, "--seed"),
        (("--resume", "--controllers", "IC,MSEA"), 3, "--controllers"),
        (("--resume", "--duration", "2.0"), 3, "--duration"),
        (("--resume", "--vary", str(vary)), 3, "--vary"),
    ):
        assert campaign(out, *extra, seed=seed) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1
        assert err.startswith(f"msea-drake campaign: error: --resume: {named} differs")
    # Without --resume, an unfinished campaign is not overwritten.
    assert campaign(out) == 2
    assert "add --resume" in capsys.readouterr().err
    assert campaign(tmp_path / "empty", "--resume") == 2
    assert "holds no campaign to resume" in capsys.readouterr().err
    # The same arguments (and a larger --samples, which extends it) are accepted.
    CALLS.clear()
    ACTIONS.clear()
    assert campaign(out, "--resume", samples=12) == 0
    assert len(CALLS) == (12 - 2) * 3
    assert sorted(results(out)["sample"].unique()) == list(range(12))


def test_a_failing_run_is_an_error_row_with_its_message_and_command(tmp_path):
    out = tmp_path / "out"
    assert campaign(out, samples=12, seed=4) == 0
    frame = pd.read_parquet(out / "results.parquet")
    failed = frame[frame["error"].notna()]
    assert len(failed) and set(failed["controller"]) == {"SEA"}
    assert len(frame) == 36  # nothing dropped
    message = "RuntimeError: Spatial inertia fails SpatialInertia::IsPhysicallyValid()."
    assert (failed["error_message"] == message).all()
    assert failed["reproduce"].str.startswith("msea-drake paper --scenario").all()
    assert frame[frame["error"].isna()]["reproduce"].isna().all()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["error_count"] == len(failed) == summary["controllers"]["SEA"]["errors"]
    assert summary["errors"][0]["error"] == message
    violations = pd.read_csv(out / "violations.csv")
    assert (violations[violations["name"] == "error"]["message"] == message).all()


def test_error_message_names_the_cause_not_the_last_line():
    assert (
        error_message(DRAKE_ERROR)
        == "RuntimeError: Spatial inertia fails SpatialInertia::IsPhysicallyValid()."
    )
    chained = (
        "Traceback (most recent call last):\n  File 'a'\nKeyError: 'x'\n\n"
        "During handling of the above exception, another exception occurred:\n\n"
        "Traceback (most recent call last):\n  File 'b'\nValueError: k = 2 is out of range\n"
    )
    assert error_message(chained) == "ValueError: k = 2 is out of range"
    lost = "task failed: KilledWorker: lost"
    assert error_message(f"{lost}\nmore") == lost
    assert error_message(None) is None


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        ("parameters:\n  a: {distribution: [\n", "not valid YAML"),
        ("parameters: [1, 2\n  x: : y\n", "not valid YAML"),
        (None, "no such file"),
    ],
)
def test_vary_with_a_yaml_error_or_a_missing_file_is_one_error_line(
    tmp_path, capsys, content, expected
):
    vary = tmp_path / "vary.yaml"
    if content is not None:
        vary.write_text(content)
    argv = ["campaign", "--samples", "2", "--serial", "--vary", str(vary), "--out", str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"msea-drake campaign: error: --vary {vary}: {expected}")


@pytest.mark.parametrize("mass", [1e300, 1e5, 1e-300, 1e-3])
def test_validation_refuses_obstacle_masses_drake_refuses(mass):
    with pytest.raises(ValueError, match=r"obstacle\.mass_kg = .* must lie in \[0\.01, 1000\.0\]"):
        Scenario().with_values({"obstacle.mass_kg": mass})
    for accepted in (0.01, 5.0, 1000.0):
        assert Scenario().with_values({"obstacle.mass_kg": accepted}).obstacle.mass_kg == accepted


def test_a_spread_drawing_a_refused_mass_redraws_it_and_names_the_key(tmp_path, capsys):
    vary = tmp_path / "v.yaml"
    vary.write_text(
        "parameters:\n  obstacle.mass_kg: "
        "{distribution: choice, values: [5.0, 1.0e+300], weights: [3, 1]}\n"
    )
    from msea_drake.campaign.sampling import draw_samples, load_spread

    samples = draw_samples(Scenario(), load_spread(vary), 4, campaign_seed=0)
    assert all(sample.scenario.obstacle.mass_kg == 5.0 for sample in samples)
    refused = [sample for sample in samples if sample.refused_draws]
    assert refused and "obstacle.mass_kg = 1e+300 is out of range" in refused[0].refusal
