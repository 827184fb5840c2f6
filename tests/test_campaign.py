"""Campaign engine and outputs: serial vs Dask, failures, schema, summary, CLI."""

import json
import math
import shlex
import sys
import types

import pandas as pd
import pytest

from msea_drake.campaign.engine import flatten_metrics, records_equal, run_samples
from msea_drake.campaign.sampling import draw_samples
from msea_drake.campaign.summary import write_outputs
from msea_drake.cli import build_parser, main
from msea_drake.core.spread import Choice, Spread, Uniform
from msea_drake.scenes.slider.campaign import DEFAULT_SPREAD, run_sample
from msea_drake.scenes.slider.scenario import Scenario, load_scenario

CONTROLLERS = ("IC", "SEA", "MSEA")
#: Every controller of the slider scene (the real campaign test runs them all).
SCENE_CONTROLLERS = ("IC", "SEA", "MSEA", "SSM")


def fake_run_sample(scenario, controller_name):
    """A cheap stand-in scene: metrics from the scenario; "boom" makes SEA raise."""
    if scenario.name == "boom" and controller_name == "SEA":
        raise RuntimeError("SEA exploded on purpose")
    energy = scenario.msea.safe_energy_J
    # MSEA: least force; its RMSE beats IC only when E_SAFE > 1, SEA always.
    force = {"IC": 300.0, "SEA": 200.0, "MSEA": 100.0 * energy}[controller_name]
    rmse = {"IC": 0.3, "SEA": 0.8, "MSEA": 0.6 - 0.3 * energy}[controller_name]
    return {
        "peak_interaction_force_N": force,
        "tracking_rmse_free_m": rmse,
        "max_energy_stage3_J": energy if controller_name == "MSEA" else None,
        "stage_time_s": {"I": 1.0, "II": 0.5, "III": 0.5} if controller_name == "MSEA" else None,
        "contact_intervals_s": [[0.5, 1.0]],
        "all_finite": True,
        "wall_time_s": 0.001,
        "violations": [],
    }


FAKE_SPREAD = Spread(
    {
        "name": Choice(("ok", "ok", "ok", "boom")),
        "msea.safe_energy_J": Uniform(0.5, 1.5),
        "obstacle.body_region": Choice(("hand", "chest")),
    }
)


@pytest.fixture(scope="module")
def dask_client():
    """A LocalCluster of 2 single-threaded worker processes, shared by the module."""
    from distributed import Client

    from msea_drake.campaign.engine import start_local_cluster

    cluster = start_local_cluster(2)
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()


@pytest.mark.slow
def test_four_sample_campaign_is_identical_serial_and_on_two_dask_workers(dask_client, tmp_path):
    # 1.5 s: the first contact of most samples (Section V's is at 1 s).
    base = Scenario().with_values({"duration_s": 1.5})
    samples = draw_samples(base, DEFAULT_SPREAD, 4, campaign_seed=2)
    serial = run_samples(run_sample, samples, SCENE_CONTROLLERS, serial=True, progress=None)
    distributed = run_samples(
        run_sample, samples, SCENE_CONTROLLERS, client=dask_client, progress=None
    )
    assert distributed.engine["workers"] == 2
    assert distributed.engine["tasks"] == 16  # one run per task
    assert serial.completed == distributed.completed == [0, 1, 2, 3]
    assert len(serial.records) == 16
    assert all(record["error"] is None for record in serial.records)
    assert records_equal(serial.records, distributed.records)
    # The comparison is not vacuous: a real metric differs between samples.
    peaks = {record["peak_interaction_force_N"] for record in serial.records}
    assert len(peaks) > 3
    # The written tables agree too (up to the wall time).
    frames = []
    for name, result in (("serial", serial), ("dask", distributed)):
        write_outputs(tmp_path / name, samples, result, {"scene": "slider"}, SCENE_CONTROLLERS)
        frames.append(pd.read_parquet(tmp_path / name / "results.parquet"))
    pd.testing.assert_frame_equal(
        frames[0].drop(columns="wall_time_s"), frames[1].drop(columns="wall_time_s")
    )


def test_records_do_not_depend_on_the_worker_count_or_the_task_size(dask_client, monkeypatch):
    """Serial, 1 worker, 2 workers, 1 or 5 runs per task: the same records."""
    from distributed import Client

    from msea_drake.campaign.engine import start_local_cluster

    # The cross-run check runs in this process once a sample's runs are in.
    fake = types.ModuleType("msea_drake.invariants")
    fake.check_pair = lambda msea, ic: [
        types.SimpleNamespace(
            name="pair", time_s=None, value=msea["peak_interaction_force_N"], limit=0.0, message=""
        )
    ]
    monkeypatch.setitem(sys.modules, "msea_drake.invariants", fake)
    samples = draw_samples(Scenario(), FAKE_SPREAD, 9, campaign_seed=7)
    serial = run_samples(fake_run_sample, samples, CONTROLLERS, serial=True, progress=None)
    results = [
        run_samples(fake_run_sample, samples, CONTROLLERS, client=dask_client, progress=None),
        run_samples(
            fake_run_sample,
            samples,
            CONTROLLERS,
            client=dask_client,
            progress=None,
            runs_per_task=5,
        ),
    ]
    with start_local_cluster(1) as cluster, Client(cluster) as client:
        results.append(
            run_samples(fake_run_sample, samples, CONTROLLERS, client=client, progress=None)
        )
    assert [result.engine["workers"] for result in results] == [2, 2, 1]
    assert results[1].engine["tasks"] == math.ceil(9 * 3 / 5)
    for result in results:
        assert result.completed == list(range(9))
        assert records_equal(result.records, serial.records)
        msea = [record for record in result.records if record["controller"] == "MSEA"]
        assert all(record["violations"][0]["name"] == "pair" for record in msea)
    with pytest.raises(ValueError, match="runs_per_task"):
        run_samples(fake_run_sample, samples, CONTROLLERS, serial=True, runs_per_task=0)


def test_a_failing_sample_is_recorded_and_the_campaign_goes_on(dask_client):
    samples = draw_samples(Scenario(), FAKE_SPREAD, 12, campaign_seed=4)
    boom = [sample.index for sample in samples if sample.scenario.name == "boom"]
    assert 0 < len(boom) < 12
    for result in (
        run_samples(fake_run_sample, samples, CONTROLLERS, serial=True, progress=None),
        run_samples(fake_run_sample, samples, CONTROLLERS, client=dask_client, progress=None),
    ):
        assert result.completed == list(range(12)) and not result.interrupted
        failed = [(r["sample"], r["controller"]) for r in result.records if r["error"]]
        assert failed == [(index, "SEA") for index in boom]
        error = next(r["error"] for r in result.records if r["error"])
        assert "RuntimeError: SEA exploded on purpose" in error
        # The other controllers of a failing sample still have their metrics.
        msea = next(
            r for r in result.records if r["sample"] == boom[0] and r["controller"] == "MSEA"
        )
        assert msea["error"] is None and msea["peak_interaction_force_N"] > 0.0


def test_ctrl_c_keeps_what_is_done():
    samples = draw_samples(Scenario(), FAKE_SPREAD, 5, campaign_seed=4)
    calls = []

    def interrupting(scenario, controller_name):
        calls.append(controller_name)
        if len(calls) > 7:  # during the third sample
            raise KeyboardInterrupt
        return {"peak_interaction_force_N": 1.0}

    result = run_samples(interrupting, samples, ("IC", "MSEA"), serial=True, progress=None)
    assert result.interrupted and result.completed == [0, 1, 2]
    assert len(result.records) == 6


def test_results_parquet_schema_summary_and_violations(tmp_path, monkeypatch):
    # A stand-in invariants module: one violation per MSEA/IC pair.
    fake = types.ModuleType("msea_drake.invariants")
    fake.check_run = lambda scenario, log: []
    fake.check_pair = lambda msea, ic: [
        types.SimpleNamespace(
            name="msea_not_worse_than_ic",
            time_s=None,
            value=msea["peak_interaction_force_N"],
            limit=ic["peak_interaction_force_N"],
            message="fake",
        )
    ]
    monkeypatch.setitem(sys.modules, "msea_drake.invariants", fake)
    samples = draw_samples(Scenario(), FAKE_SPREAD, 8, campaign_seed=4)
    result = run_samples(fake_run_sample, samples, CONTROLLERS, serial=True, progress=None)
    summary = write_outputs(tmp_path, samples, result, {"scene": "fake"}, CONTROLLERS)
    frame = pd.read_parquet(tmp_path / "results.parquet")

    assert len(frame) == 8 * 3
    assert list(frame[["sample", "controller"]].itertuples(index=False, name=None))[:3] == [
        (0, "IC"),
        (0, "SEA"),
        (0, "MSEA"),
    ]
    expected = {
        "sample": "int64",
        "controller": "string",
        "seed": "int64",
        "refused_draws": "int64",
        "error": "string",
        "name": "string",
        "msea.safe_energy_J": "float64",
        "obstacle.body_region": "string",
        "obstacle.bubble.obstacle_mass_kg": "float64",
        "peak_interaction_force_N": "float64",
        "tracking_rmse_free_m": "float64",
        "max_energy_stage3_J": "float64",
        "stage_time_s_III": "float64",
        "contact_intervals_s_count": "Int64",
        "all_finite": "boolean",
        "iso_transient_force_limit_N": "float64",
        "iso_within_limit": "boolean",
        "violation_count": "int64",
        "violations": "string",
    }
    dtypes = {column: str(frame[column].dtype) for column in expected}
    dtypes = {k: ("string" if v in ("str", "string") else v) for k, v in dtypes.items()}
    assert dtypes == expected
    assert "stage_time_s" not in frame.columns  # only its flattened parts
    msea = frame[frame["controller"] == "MSEA"]
    assert (msea["violation_count"] == 1).all()
    assert json.loads(msea["violations"].iloc[0])[0]["name"] == "msea_not_worse_than_ic"

    # ISO/TS 15066: the IC force (300 N) exceeds the hand's and chest's 280 N.
    ic = summary["controllers"]["IC"]
    assert ic["iso15066"]["fraction_within"] == 0.0 and ic["iso15066"]["contacts"] == 8
    assert summary["controllers"]["SEA"]["iso15066"]["fraction_within"] == 1.0
    assert summary["controllers"]["MSEA"]["violations"]["by_name"] == {"msea_not_worse_than_ic": 8}
    stats = summary["controllers"]["MSEA"]["metrics"]["peak_interaction_force_N"]
    energies = [s.scenario.msea.safe_energy_J for s in samples]
    assert stats["median"] == pytest.approx(100.0 * float(pd.Series(energies).median()))
    # MSEA dominates IC exactly when E_SAFE > 1 (fake law), SEA always.
    sea_ok = [s for s in samples if s.scenario.name != "boom"]
    dominance = summary["dominance"]
    assert dominance["msea_dominates_ic"]["fraction"] == pytest.approx(
        sum(e > 1.0 for e in energies) / 8
    )
    assert dominance["msea_dominates_sea"]["samples"] == len(sea_ok)
    assert dominance["msea_dominates_sea"]["fraction"] == 1.0

    violations = pd.read_csv(tmp_path / "violations.csv")
    names = set(violations["name"])
    assert names == {"msea_not_worse_than_ic", "iso15066_transient_force"} | (
        {"error"} if len(sea_ok) < 8 else set()
    )
    row = violations[violations["name"] == "iso15066_transient_force"].iloc[0]
    assert row["controller"] == "IC" and row["value"] == 300.0 and row["limit"] == 280.0
    # Its command parses with the main CLI and its scenario file reloads exactly.
    args = build_parser().parse_args(shlex.split(row["command"])[1:])
    assert args.command == "paper" and args.controllers == ("IC",)
    assert load_scenario(args.scenario) == samples[int(row["sample"])].scenario
    assert args.seed == samples[int(row["sample"])].seed
    assert (tmp_path / "pareto.png").stat().st_size > 10_000


def test_flatten_metrics_keeps_scalars_and_counts_lists():
    flat = flatten_metrics(
        {"a_N": 1.0, "b": math.nan, "c": {"I": 2.0}, "d": [[0, 1], [2, 3]], "e": None}
    )
    assert flat == {"a_N": 1.0, "b": None, "c_I": 2.0, "d_count": 2, "e": None}


def test_cli_refuses_unknown_scenes_and_controllers_clearly(tmp_path, capsys):
    assert main(["campaign", "--scene", "moon", "--samples", "2", "--out", str(tmp_path)]) == 2
    assert "moon" in capsys.readouterr().err
    # PFL needs a body region in reach: the slider leaves it out.
    argv = ["campaign", "--scene", "slider", "--samples", "2", "--controllers", "PFL"]
    assert main([*argv, "--out", str(tmp_path)]) == 2
    assert "scene 'slider' does not provide it" in capsys.readouterr().err
    assert main(["campaign", "--samples", "2", "--runs-per-task", "0", "--out", "x"]) == 2
    assert "--runs-per-task = 0 is out of range" in capsys.readouterr().err
    assert main(["campaign", "--samples", "2", "--controllers", "XYZ", "--out", "x"]) == 2
    assert "not a known controller" in capsys.readouterr().err


def test_cli_serial_campaign_writes_every_output(tmp_path, capsys):
    vary = tmp_path / "vary.yaml"
    vary.write_text(
        "parameters:\n"
        "  msea.safe_energy_J: {distribution: log_uniform, low: 0.5, high: 2.0}\n"
        "  obstacle.body_region: {distribution: choice, values: [chest]}\n"
    )
    out = tmp_path / "out"
    argv = ["campaign", "--samples", "2", "--seed", "3", "--duration", "0.3", "--serial"]
    assert main([*argv, "--vary", str(vary), "--controllers", "ic,msea", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "2/2 samples" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["campaign"]["controllers"] == ["IC", "MSEA"]
    assert summary["campaign"]["parameters"] == [
        "msea.safe_energy_J",
        "obstacle.body_region",
        "obstacle.bubble.obstacle_mass_kg",
        "obstacle.bubble.obstacle_stiffness_n_per_m",
    ]
    frame = pd.read_parquet(out / "results.parquet")
    assert len(frame) == 4 and frame["error"].isna().all()
    assert (frame["sim_time_s"] > 0.29).all()


def test_a_registered_scene_plugs_in_with_its_own_reproduce_command(tmp_path):
    """The one registration point: register_scene, then every piece finds the scene."""
    from msea_drake.scenes import registry as scenes

    def command(scenario_path, scenario, controller, out_dir):
        return f"my-arm-job --scenario {scenario_path} --controller {controller}"

    spec = scenes.register_scene(
        "fake_scene",
        fake_run_sample,
        default_spread=FAKE_SPREAD,
        load_scenario=lambda path: Scenario(),
        controllers=CONTROLLERS,
        reproduce_command=command,
    )
    try:
        assert scenes.get_scene("fake_scene") is spec
        assert scenes.check_controllers(spec, ["ic", "MSEA"]) == ("IC", "MSEA")
        with pytest.raises(ValueError, match="does not provide it"):
            scenes.check_controllers(spec, ["SSM"])
        samples = draw_samples(spec.load_scenario(None), spec.default_spread, 6, campaign_seed=4)
        result = run_samples(spec.run_sample, samples, CONTROLLERS, serial=True, progress=None)
        write_outputs(tmp_path, samples, result, {"scene": "fake_scene"}, CONTROLLERS)
        violations = pd.read_csv(tmp_path / "violations.csv")
        assert len(violations) and all(
            line.startswith("my-arm-job --scenario") for line in violations["command"]
        )
    finally:
        scenes._SCENES.pop("fake_scene", None)
