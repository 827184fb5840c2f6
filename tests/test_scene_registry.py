"""The scene table (msea_drake/scenes/registry.py, docs/campaigns.md "Adding a scene").

A scene is its folder plus one ``SceneSpec`` row; the command line generates
each scene's subcommands and help from the rows and names no scene itself.
"""

import ast
import dataclasses
import re
from pathlib import Path

import pytest

import msea_drake
from msea_drake import cli
from msea_drake.cli import EXIT_BAD_INPUT, main
from msea_drake.scenes import registry
from msea_drake.scenes.registry import SCENES, add_scene, remove_scene, scene_spec, scene_specs

PACKAGE = Path(msea_drake.__file__).resolve().parent


@pytest.fixture
def dummy_scene():
    """A row named "dummy" with the slider's functions and the job command "dummy-job"."""
    slider = scene_spec("slider")
    spec = add_scene(
        dataclasses.replace(
            slider,
            name="dummy",
            job=dataclasses.replace(slider.job, command="dummy-job", help="run {controllers}"),
            view_note="",
            default=False,
        )
    )
    yield spec
    remove_scene("dummy")


def test_a_registered_row_gets_its_subcommands_and_help(dummy_scene, capsys, tmp_path):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    # The scene jobs, then the two LCM processes (not scenes: docs/hardware.md).
    assert "{paper,view,describe,campaign,falsify,arm,dummy-job,robot-sim,control}" in out
    assert re.search(r"dummy-job\s+run IC, SEA, SSM and MSEA\n", out)
    assert main(["dummy-job", "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: msea-drake dummy-job [-h] [--out OUT]")
    assert "--meshcat" in out and "comma-separated subset of IC,SEA,SSM,MSEA" in out
    assert main(["view", "--help"]) == 0
    assert "{slider,arm,dummy}" in capsys.readouterr().out
    assert main(["describe", "--help"]) == 0
    assert "describe: slider (default), arm or dummy" in " ".join(capsys.readouterr().out.split())
    # describe dispatches through the row: the slider's loader, the scene's label.
    assert main(["describe", "dummy"]) == 0
    assert capsys.readouterr().out.startswith("# msea-drake scenario 'paper'")
    assert main(["describe", "dummy", "--scenario", str(tmp_path)]) == EXIT_BAD_INPUT
    assert capsys.readouterr().err.startswith(f"error: {tmp_path}: a directory")
    # The job's own options are parsed from the row.
    args = cli.build_parser().parse_args(["dummy-job", "--controllers", "ic,msea"])
    assert args.controllers == ("IC", "MSEA") and args.out == Path("out/paper")


def test_a_removed_row_leaves_the_command_line(capsys):
    slider = scene_spec("slider")
    add_scene(
        dataclasses.replace(
            slider,
            name="dummy",
            default=False,
            job=registry.JobCommand("dummy-job", "run", "", (), slider.job.run),
        )
    )
    remove_scene("dummy")
    assert main(["--help"]) == 0
    assert "dummy" not in capsys.readouterr().out


def test_cli_names_no_scene():
    """cli.py has no string (docstrings included) naming a scene or a scene's job command."""
    source = (PACKAGE / "cli.py").read_text()
    tree = ast.parse(source)
    words = {spec.name for spec in scene_specs()} | {spec.job.command for spec in scene_specs()}
    assert {"slider", "arm", "paper"} <= words
    pattern = re.compile(r"\b(" + "|".join(sorted(words)) + r")\b")
    strings = [
        node.value
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and isinstance(node.value, str)
    ]
    named = [text for text in strings if pattern.search(text)]
    assert named == []
    modules = [
        node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.module
    ] + [
        alias.name
        for node in ast.walk(tree)
        if isinstance(node, ast.Import)
        for alias in node.names
    ]
    packages = {spec.package for spec in scene_specs()}
    assert not [m for m in modules if any(m == p or m.startswith(p + ".") for p in packages)]
    # Nor any identifier spelling one (``_run_arm``, ``_ARM_CONTROLLER_NAMES``).
    identifiers = {node.id for node in ast.walk(tree) if isinstance(node, ast.Name)} | {
        node.name for node in ast.walk(tree) if isinstance(node, (ast.FunctionDef, ast.ClassDef))
    }
    assert not [name for name in identifiers if re.search(r"(?i)slider|arm|paper", name)]


def test_every_row_resolves_and_owns_its_yamls():
    packaged = sorted(path.name for path in (PACKAGE / "scenarios").glob("*.yaml"))
    owned = sorted(name for spec in scene_specs() for name in spec.scenarios)
    assert owned == packaged  # each packaged YAML belongs to exactly one scene
    assert sum(spec.default for spec in scene_specs()) == 1
    for spec in scene_specs():
        scenario_type = spec.get("scenario_type")
        scenario = spec.get("load_scenario")(None)
        assert isinstance(scenario, scenario_type)
        # Its first packaged YAML is its default scenario.
        assert spec.get("load_scenario")(PACKAGE / "scenarios" / spec.scenarios[0]) == scenario
        assert set(spec.get("default_controllers")) <= set(spec.get("controllers"))
        for field in ("build", "simulate", "viewer"):
            assert callable(spec.get(field)), (spec.name, field)
        assert callable(spec.resolve(spec.job.run))
        if spec.describe_lines is not None:
            assert all(isinstance(line, str) for line in spec.get("describe_lines")(scenario))
        # The campaign hooks of the row's module are the scene's.
        campaign = registry.get_scene(spec.name)
        assert campaign.name == spec.name
        assert campaign.load_scenario is spec.get("load_scenario")
        assert tuple(campaign.controllers) == tuple(spec.get("controllers"))


def test_rows_refuse_a_taken_command_and_a_second_default():
    slider = scene_spec("slider")
    with pytest.raises(ValueError, match="job command 'paper' of scene 'other'"):
        add_scene(dataclasses.replace(slider, name="other", default=False))
    arm = scene_spec("arm")
    with pytest.raises(ValueError, match="cannot be the default"):
        add_scene(
            dataclasses.replace(
                arm,
                name="other",
                default=True,
                job=registry.JobCommand("other-job", "run", "", (), arm.job.run),
            )
        )
    assert "other" not in SCENES
    with pytest.raises(ValueError, match="kind = 'number' is not allowed"):
        registry.CliOption("--x", "number")


@pytest.mark.parametrize("argv", [["bogus"], ["bogus", "--help"], ["Paper"]])
def test_an_unknown_command_says_so(argv, capsys):
    assert main(argv) == EXIT_BAD_INPUT
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == (
        f"error: command: {argv[0]}: unknown, it must be one of paper, view, describe, "
        "campaign, falsify, arm, robot-sim, control (msea-drake --help)\n"
    )
