"""The command line refuses bad input with one line and exit code 2 (issue 8)."""

import json
import subprocess
import sys

import pytest

from msea_drake.cli import EXIT_BAD_INPUT, main
from msea_drake.scenes.slider.scenario import (
    Scenario,
    load_scenario,
    scenario_from_yaml,
    scenario_to_yaml,
)

BAD_SCENARIOS = {
    # file content -> (key path or None for the file, value as printed)
    "robot: {mass_kg: [1, 2]}\n": ("robot.mass_kg", "[1, 2]"),
    "robot: {mass_kg: null}\n": ("robot.mass_kg", "null"),
    "robot: {mass_kg: heavy}\n": ("robot.mass_kg", "'heavy'"),
    "robot: {mass_kg: true}\n": ("robot.mass_kg", "true"),
    "robot: {mass_kg: -1}\n": ("robot.mass_kg", "-1.0"),
    "robot: {mass: 1}\n": ("robot.mass", "unknown key"),
    "robot: [1, 2]\n": ("robot", "[1, 2]"),
    "estimator: {window_size: 2.5}\n": ("estimator.window_size", "2.5"),
    "estimator: {mode: 3}\n": ("estimator.mode", "3"),
    "msea: {switching: {force_margin_N: .nan}}\n": ("msea.switching.force_margin_N", "nan"),
    "robot: {mass_kg: 1000}\n": ("msea.max_energy_J", "10.0"),  # Remark 5
    "robot: {mass_kg: 1\n": (None, None),  # malformed YAML
    "- 1\n- 2\n": (None, "[1, 2]"),
}


def _error_line(capsys):
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("error: ")
    assert "Traceback" not in captured.err + captured.out
    return lines[0]


@pytest.mark.parametrize("text", list(BAD_SCENARIOS))
def test_bad_scenario_file_gives_one_line_and_exit_code_2(text, tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    assert main(["describe", "--scenario", str(path)]) == EXIT_BAD_INPUT
    line = _error_line(capsys)
    key, value = BAD_SCENARIOS[text]
    where, shown, allowed = line[len("error: ") :].split(": ", 2)
    assert where == (key or str(path))
    if value is not None:
        assert shown == value
    assert allowed  # says what is allowed


@pytest.mark.parametrize("kind", ["missing", "directory"])
def test_missing_file_or_directory(kind, tmp_path, capsys):
    path = tmp_path / "nothing.yaml" if kind == "missing" else tmp_path
    assert main(["paper", "--scenario", str(path), "--out", str(tmp_path / "out")]) == 2
    line = _error_line(capsys)
    assert line.startswith(f"error: {path}: ")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "argv, where",
    [
        (["view", "--rate", "-1"], "--rate"),
        (["view", "--port", "1"], "--port"),
        (["view", "--port", "http"], "--port"),
        (["paper", "--duration", "0"], "--duration"),
        (["paper", "--duration", "nan"], "--duration"),
        (["paper", "--seed", "-3"], "--seed"),
        (["paper", "--controllers", "IC,XY"], "--controllers"),
        (["--duration", "abc"], "--duration"),  # paper is the default command
        (["describe", "--bogus"], "unrecognized arguments"),
    ],
)
def test_bad_options_give_one_line_and_exit_code_2(argv, where, capsys):
    assert main(argv) == EXIT_BAD_INPUT
    assert _error_line(capsys).startswith(f"error: {where}")


def test_debug_shows_the_traceback(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text("robot: {mass_kg: true}\n")
    assert main(["describe", "--scenario", str(path), "--debug"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "Traceback" in err
    assert err.splitlines()[-1] == "error: robot.mass_kg: true: must be a number"


def test_console_script_exit_code(tmp_path):
    """The installed entry point really exits with 2 (not only main's return)."""
    result = subprocess.run(
        [sys.executable, "-m", "msea_drake.cli", "describe", "--scenario", str(tmp_path)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == EXIT_BAD_INPUT
    assert result.stderr.strip() == f"error: {tmp_path}: a directory: must be a scenario YAML file"


def test_describe_prints_yaml_that_loads_back(capsys, tmp_path):
    assert main(["describe"]) == 0
    text = capsys.readouterr().out
    assert scenario_from_yaml(text) == load_scenario()
    path = tmp_path / "pasted.yaml"
    path.write_text(text)
    assert load_scenario(path) == load_scenario()


def test_scenario_yaml_round_trip_of_unusual_values():
    scenario = Scenario().with_values(
        {
            "name": 'with "quotes": and colons',
            "sensor.noise_sigma_m": 1e-05,
            "robot.max_jerk_m_per_s3": 1.5e20,
            "contact.dissipation_s_per_m": 0.0,
            "obstacle.bubble.obstacle_mass_kg": 2.5e-7,
            "msea.max_tank_energy_J": 1e20,
        }
    )
    assert scenario_from_yaml(scenario_to_yaml(scenario)) == scenario


def test_number_like_strings_are_numbers():
    # A YAML 1.1 loader reads 1e3 (no dot) as a string: still a number here.
    assert scenario_from_yaml("msea: {max_tank_energy_J: 1e3}").msea.max_tank_energy_J == 1000.0


def test_paper_help_has_a_description(capsys):
    assert main(["paper", "--help"]) == 0
    out = capsys.readouterr().out
    assert "summary.json" in out and "replay.html" in out and "--meshcat" in out


@pytest.mark.slow
def test_short_run_without_contact_writes_null_claims_and_a_note(tmp_path, capsys):
    out = tmp_path / "short"
    argv = ["paper", "--duration", "0.5", "--out", str(out), "--no-figures"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["claims"]["msea_peak_force_over_ic"] is None
    assert summary["claims"]["msea_stage3_energy_over_safe"] is None
    assert "no contact" in summary["claims_note"]
    # The free-motion claims are still defined.
    assert summary["claims"]["msea_free_rmse_over_ic"] > 0.0
    # The replay is recorded by a private Meshcat: its URL is not printed.
    assert "http" not in printed
    assert (out / "replay.html").exists()
