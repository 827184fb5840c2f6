"""The command line's help says what each command runs (issue 27, section 5).

An unknown command is named, with the list of commands, and exits 2 (not
the default command's help); the default command still takes options
directly (``msea-drake --out X``). Every controller of the controller table
appears in the help of each command that takes ``--controllers``, and the
help's lists are the ones the commands run.
"""

import argparse
import re
import subprocess
import sys

import pytest

from msea_drake import cli
from msea_drake.campaign.cli import prepare_campaign
from msea_drake.cli import EXIT_BAD_INPUT, _command_names, build_parser, main
from msea_drake.controllers.registry import controller_specs
from msea_drake.scenes.registry import get_scene, scene_specs


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    """Command name -> its parser."""
    (action,) = (
        action
        for action in build_parser()._actions
        if isinstance(action, argparse._SubParsersAction)
    )
    return dict(action.choices)


def _takes_controllers(parser) -> bool:
    return any("--controllers" in action.option_strings for action in parser._actions)


def _top_help_line(command: str) -> str:
    """The command's entry in ``msea-drake --help``, joined onto one line."""
    text = build_parser().format_help()
    entries = re.split(r"\n    (?=\S)", text.split("positional arguments:")[1])
    (entry,) = (entry for entry in entries if entry.split()[0] == command)
    return " ".join(entry.split()[1:])


@pytest.mark.parametrize("argv", [["nosuch"], ["robot-simulator", "--help"], ["ARM"]])
def test_an_unknown_command_is_one_line_naming_it_and_the_commands(argv, capsys):
    assert main(argv) == EXIT_BAD_INPUT
    captured = capsys.readouterr()
    assert captured.out == ""  # not paper's help
    (line,) = captured.err.splitlines()
    assert line.startswith(f"error: command: {argv[0]}: unknown")
    listed = line.split("it must be one of ", 1)[1].removesuffix(" (msea-drake --help)")
    assert listed.split(", ") == list(_command_names())
    assert set(_command_names()) == set(_subparsers())


def test_the_console_script_exits_2_on_an_unknown_command():
    done = subprocess.run(
        [sys.executable, "-m", "msea_drake.cli", "nosuch"], capture_output=True, text=True
    )
    assert done.returncode == EXIT_BAD_INPUT
    assert done.stdout == ""
    assert "nosuch: unknown" in done.stderr and "arm" in done.stderr


def test_options_first_still_run_the_default_command(capsys, tmp_path):
    # paper is the default: its own option, refused, with paper's message.
    argv = ["--duration", "0", "--out", str(tmp_path / "out")]
    assert main(argv) == EXIT_BAD_INPUT
    assert capsys.readouterr().err.startswith("error: --duration")
    assert build_parser().parse_args(["paper", "--out", "x"]).command == "paper"


def test_every_controller_of_the_table_is_in_each_controllers_help():
    parsers = {name: parser for name, parser in _subparsers().items() if _takes_controllers(parser)}
    assert {"paper", "arm", "campaign"} <= set(parsers)
    for name, parser in parsers.items():
        (action,) = (a for a in parser._actions if "--controllers" in a.option_strings)
        words = set(re.findall(r"[A-Z]+", action.help))
        for spec in controller_specs():
            assert spec.name in words, (name, spec.name, action.help)


def test_the_help_says_what_each_job_runs():
    for spec in scene_specs():
        command = spec.job.command
        runs = build_parser().parse_args([command]).controllers
        line = _top_help_line(command)
        assert line.startswith(f"run {cli._and(runs)}"), line
        extra = [name for name in spec.get("controllers") if name not in runs]
        if extra:
            assert f"--controllers adds {cli._and(extra)}" in line, line
        else:
            assert "--controllers adds" not in line, line
    assert _top_help_line("paper").startswith("run IC, SEA, SSM and MSEA;")
    assert _top_help_line("arm").startswith("run IC, SEA and MSEA (--controllers adds SSM and PFL)")
    (paper,) = (a for a in _subparsers()["paper"]._actions if "--controllers" in a.option_strings)
    assert "not on this scene: PFL (needs body_regions)" in paper.help


def test_campaign_help_gives_each_scenes_defaults_as_run():
    (action,) = (
        a for a in _subparsers()["campaign"]._actions if "--controllers" in a.option_strings
    )
    for spec in scene_specs():
        campaign = get_scene(spec.name)
        default = campaign.campaign_controllers
        shown = "all" if tuple(default) == tuple(campaign.controllers) else ",".join(default)
        assert f"{spec.name} {','.join(campaign.controllers)} (default {shown})" in action.help
        args = build_parser().parse_args(
            ["campaign", "--scene", spec.name, "--samples", "1", "--out", "x"]
        )
        assert tuple(prepare_campaign(args)[3]) == tuple(default)
