"""Command line: ``msea-drake COMMAND ...``.

The commands come from the scene table (``msea_drake.scenes.registry``): each
scene's job (its row's ``job``, the default scene's is the default command),
``view [SCENE]``, ``describe [SCENE]`` and ``campaign``. This module names no
scene: the subcommands, their options and their help are generated from the
rows, and the help's lists of controllers from the rows and the controller
table (what a job runs, what ``--controllers`` adds, and which of the
table's controllers a scene does not offer). Options before any command go
to the default command (``msea-drake --out X``); an unknown command is one
line naming it and the commands, exit code 2.

Every bad input (an option value, a scenario file, a scenario value) ends the
command with exit code 2 and one line on stderr,
``error: <key path or file>: <value>: <what is allowed>``, and never with a
traceback; ``--debug`` shows the traceback as well. A scenario that a job
refuses before it simulates (a ScenarioError of a scene's checks against its
model, docs/robot_checks.md) is bad input too. Any other failure exits with
code 1 and one ``error:`` line.
"""

import argparse
import functools
import math
import sys
import traceback
from pathlib import Path

from msea_drake.campaign.cli import add_campaign_parser, run_campaign
from msea_drake.campaign.falsify_cli import FALSIFY, add_falsify_parser, run_falsify_command
from msea_drake.config import ScenarioError
from msea_drake.controllers.registry import MSEA, controller_specs
from msea_drake.diagrams.meshcat_server import HOST_HELP, LOCALHOST
from msea_drake.hardware.cli import (
    CONTROL,
    ROBOT_SIM,
    add_hardware_parsers,
    load_hardware_scenario,
    run_hardware,
)
from msea_drake.scenes.registry import CliOption, SceneSpec, default_scene, scene_specs

#: Exit code of a refused input (argparse's own convention).
EXIT_BAD_INPUT = 2
#: Exit code of a run that failed for another reason.
EXIT_FAILURE = 1

#: The commands every scene shares (besides each scene's own job).
_VIEW, _DESCRIBE, _CAMPAIGN = "view", "describe", "campaign"

# Meshcat refuses privileged ports; 0 is not offered (use the default).
_MIN_PORT, _MAX_PORT = 1024, 65535


class InputError(Exception):
    """A refused input: ``str()`` is ``"<where>: <value>: <what is allowed>"``."""

    def __init__(self, where: str, value: str, allowed: str):
        super().__init__(f"{where}: {value}: {allowed}")


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one ``error:`` line and exit code 2."""

    def error(self, message: str):
        # argparse words it "argument --rate: <type message>"; keep one line.
        if message.startswith("argument "):
            message = message[len("argument ") :]
        self.exit(EXIT_BAD_INPUT, f"error: {message}\n")


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r}: must be a finite number")
    return value


def _positive(text: str) -> float:
    value = _number(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"{text}: must be > 0")
    return value


def _non_negative(text: str) -> float:
    value = _number(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"{text}: must be >= 0 (0: as fast as possible)")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be an integer >= 0") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text}: must be an integer >= 0")
    return value


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or not _MIN_PORT <= value <= _MAX_PORT:
        raise argparse.ArgumentTypeError(
            f"{text}: must be an integer in [{_MIN_PORT}, {_MAX_PORT}] (unprivileged TCP port)"
        )
    return value


def _controllers(text: str, allowed: tuple[str, ...]) -> tuple[str, ...]:
    names = tuple(name.strip().upper() for name in text.split(",") if name.strip())
    for name in names:
        if name not in allowed:
            raise argparse.ArgumentTypeError(
                f"{name!r}: must be a comma-separated subset of {','.join(allowed)}"
            )
    if not names:
        raise argparse.ArgumentTypeError(f"{text!r}: must name at least one of {','.join(allowed)}")
    return names


def _and(names) -> str:
    """``"IC, SEA and MSEA"``."""
    names = list(names)
    return names[0] if len(names) == 1 else f"{', '.join(names[:-1])} and {names[-1]}"


def _format(text: str, spec: SceneSpec) -> str:
    """``text`` with ``{controllers}`` replaced by what the scene's job runs.

    The default controllers ("IC, SEA and MSEA"), followed by the ones
    ``--controllers`` adds where the scene offers more ("(--controllers
    adds SSM and PFL)"): the help says what a command runs, and what else
    it can.
    """
    default = tuple(spec.get("default_controllers"))
    extra = [name for name in spec.get("controllers") if name not in default]
    runs = _and(default) + (f" (--controllers adds {_and(extra)})" if extra else "")
    return text.format(controllers=runs)


def _not_offered(allowed) -> str:
    """The table's controllers a scene does not offer, and what each needs.

    ``"; not on this scene: PFL (needs body_regions)"``, or "" when the scene
    offers every controller of the table (``controllers.registry``). The
    needs named are those no offered controller has (so the scene cannot be
    known to offer them).
    """
    offered_needs = {
        need for spec in controller_specs() if spec.name in allowed for need in spec.needs
    }
    missing = [
        f"{spec.name} (needs {', '.join(n for n in spec.needs if n not in offered_needs)})"
        for spec in controller_specs()
        if spec.name not in allowed
    ]
    return f"; not on this scene: {', '.join(missing)}" if missing else ""


def _option(spec: SceneSpec, flag: str) -> CliOption:
    """The scene's job option ``flag``."""
    return next(option for option in spec.job.options if option.flag == flag)


def _add_option(parser: argparse.ArgumentParser, spec: SceneSpec, option: CliOption) -> None:
    """Adds one option of a scene's job (``CliOption.kind`` says which type)."""
    if option.kind == "flag":
        parser.add_argument(option.flag, action="store_true", help=option.help)
        return
    if option.kind == "choice":
        parser.add_argument(
            option.flag, choices=option.choices, default=option.default, help=option.help
        )
        return
    if option.kind == "controllers":
        allowed = spec.get("controllers")
        default = spec.get("default_controllers")
        help_ = option.help or (
            f"comma-separated subset of {','.join(allowed)} "
            f"(default {'all' if tuple(default) == tuple(allowed) else ','.join(default)})"
            + _not_offered(allowed)
        )
        parser.add_argument(
            option.flag,
            type=functools.partial(_controllers, allowed=tuple(allowed)),
            default=default,
            help=help_,
        )
        return
    types = {"path": Path, "seed": _seed, "positive": _positive, "text": str}
    parser.add_argument(
        option.flag, type=types[option.kind], default=option.default, help=option.help
    )


def _add_scenario_options(parser: argparse.ArgumentParser) -> None:
    """--scenario, --seed and --duration of ``view`` and ``describe`` (the default scene's help)."""
    spec = default_scene()
    for flag in ("--scenario", "--seed", "--duration"):
        _add_option(parser, spec, _option(spec, flag))


def _add_debug_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--debug", action="store_true", help="show the traceback of an error as well"
    )


def _scenario(args, load):
    """``load(args.scenario)`` with --seed and --duration applied."""
    scenario = load(args.scenario)
    changes = {}
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.duration is not None:
        changes["duration_s"] = args.duration
    try:
        return scenario.with_values(changes)
    except ValueError as error:
        option = "--duration" if args.duration is not None else "--seed"
        raise InputError(option, str(changes), str(error)) from error


def _scene_choice_help(default_note: bool) -> str:
    """``"a (default), b or c"``: the scenes, with their view notes when ``default_note``."""
    phrases = []
    for spec in scene_specs():
        notes = [spec.view_note] if default_note and spec.view_note else []
        notes += ["default"] if spec.default else []
        phrases.append(f"{spec.name} ({', '.join(notes)})" if notes else spec.name)
    return phrases[0] if len(phrases) == 1 else f"{', '.join(phrases[:-1])} or {phrases[-1]}"


def _command_names() -> tuple:
    """The subcommands, in the order ``--help`` lists them."""
    default = default_scene()
    others = tuple(spec.job.command for spec in scene_specs() if spec is not default)
    return (default.job.command, _VIEW, _DESCRIBE, _CAMPAIGN, FALSIFY, *others, ROBOT_SIM, CONTROL)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (also used for --help in the docs)."""
    default = default_scene()
    parser = _Parser(
        prog="msea-drake",
        description=(
            "Multi-stage energy-aware impedance control (MSEA) on Drake: "
            + _format(default.tagline, default)
        ),
    )
    commands = parser.add_subparsers(dest="command", parser_class=_Parser)
    _add_job_parser(commands, default)
    names = tuple(spec.name for spec in scene_specs())
    view = commands.add_parser(
        _VIEW,
        help="run a scenario live in Meshcat with sliders and buttons, until Ctrl-C",
        description=(
            "Start Meshcat, print its URL and run the scenario in real time, restarting at "
            "the end, with sliders for the main limits and buttons to restart, pause and "
            "switch controller."
        ),
    )
    view.add_argument(
        "which",
        nargs="?",
        default=default.name,
        choices=names,
        help=f"the scene to view: {_scene_choice_help(True)}",
    )
    view.add_argument("--host", default=LOCALHOST, help=HOST_HELP)
    view.add_argument(
        "--port",
        type=_port,
        default=None,
        help=f"Meshcat port in [{_MIN_PORT}, {_MAX_PORT}] (default: 7000+)",
    )
    view.add_argument(
        "--rate", type=_non_negative, default=1.0, help="real-time rate (0: as fast as possible)"
    )
    view.add_argument(
        "--controller",
        choices=default.get("controllers"),
        default=MSEA,
        help="controller to start with",
    )
    view.add_argument(
        "--max-wall", type=_positive, default=None, help="stop after this many wall seconds"
    )
    _add_scenario_options(view)
    _add_debug_option(view)
    describe = commands.add_parser(
        _DESCRIBE,
        help="print the validated scenario as YAML (paste it into a scenario file)",
        description=(
            "Print every value of the validated scenario as YAML that can be pasted into a "
            "scenario file, followed by the derived quantities as comments."
        ),
    )
    describe.add_argument(
        "which",
        nargs="?",
        default=default.name,
        choices=names,
        help=f"the scene whose scenario to describe: {_scene_choice_help(False)}",
    )
    _add_scenario_options(describe)
    _add_debug_option(describe)
    add_campaign_parser(commands)
    add_falsify_parser(commands)
    for spec in scene_specs():
        if spec is not default:
            _add_job_parser(commands, spec)
    add_hardware_parsers(commands)
    return parser


def _add_job_parser(commands, spec: SceneSpec) -> None:
    """The scene's own subcommand (its row's ``job``)."""
    job = spec.job
    parser = commands.add_parser(
        job.command,
        help=_format(job.help, spec) + (" (default)" if spec.default else ""),
        description=_format(job.description, spec),
    )
    for option in job.options:
        _add_option(parser, spec, option)
    _add_debug_option(parser)


def _guarded(args, label: str, load_scenario, run) -> int:
    """Loads the scenario, then runs; every failure is one line and an exit code.

    Args:
        args: the parsed arguments (``args.debug`` adds the traceback).
        label: the command's name in the error line.
        load_scenario: ``args -> scenario``; InputError or ValueError there
            (a ScenarioError names the file or the key path) is bad input.
        run: ``(args, scenario) -> exit code``.

    Returns:
        run's code, EXIT_BAD_INPUT (also for a ScenarioError the run raises
        before it simulates: a check of the scenario against its model),
        130 on Ctrl-C, or EXIT_FAILURE.
    """
    try:
        scenario = load_scenario(args)
    except (InputError, ValueError) as error:
        if args.debug:
            traceback.print_exc()
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        return run(args, scenario)
    except KeyboardInterrupt:
        return 130
    except ScenarioError as error:
        if args.debug:
            traceback.print_exc()
        print(f"error: {' '.join(str(error).split())}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as error:
        if args.debug:
            traceback.print_exc()
        message = " ".join(str(error).split()) or "no message"
        print(f"error: {label}: {type(error).__name__}: {message}", file=sys.stderr)
        return EXIT_FAILURE


def _scene_of(scenario) -> SceneSpec:
    """The row whose scenario type ``scenario`` is (the default scene's if none)."""
    for spec in scene_specs():
        if isinstance(scenario, spec.get("scenario_type")):
            return spec
    return default_scene()


def describe_text(scenario, spec: SceneSpec | None = None) -> str:
    """The ``describe`` output: the scenario's YAML and derived values as comments.

    Args:
        scenario: a validated scenario of any scene.
        spec: its scene's row (None: found by the scenario's type); the
            row's ``describe_lines`` adds that scene's derived values.
    """
    from msea_drake.config import scenario_to_yaml

    spec = _scene_of(scenario) if spec is None else spec
    robot = scenario.stack_config().robot
    msea = scenario.msea
    derived = [
        f"a_m = F_m / m_R = {robot.max_acceleration_m_per_s2!r} m/s^2 (eq. 8)",
        f"H(0) = s(0)^2 / 2 = {msea.initial_tank_energy_J!r} J (tank capacity "
        f"{msea.tank_capacity_J!r} J)",
        f"range cap (readings beyond d_P) = {scenario.estimator.range_cap_m!r} m",
        f"estimator max_sample_age_s = {scenario.estimator.max_sample_age_s!r} s",
    ]
    if spec.describe_lines is not None:
        derived += spec.get("describe_lines")(scenario)
    header = f"# msea-drake scenario {scenario.name!r}: every validated value\n"
    return (
        header
        + scenario_to_yaml(scenario)
        + "# derived, not scenario keys:\n"
        + "".join(f"#   {line}\n" for line in derived)
    )


def _loader(spec: SceneSpec):
    """``args -> scenario``: the scene's loader with --seed and --duration applied."""
    return lambda args: _scenario(args, load=spec.get("load_scenario"))


def _view(spec: SceneSpec):
    """``(args, scenario) -> 0``: the scene's live viewer, until Ctrl-C or --max-wall."""

    def run(args, scenario) -> int:
        viewer = spec.get("viewer")(
            scenario, args.controller, host=args.host, port=args.port, realtime_rate=args.rate
        )
        viewer.run(max_wall_s=args.max_wall)
        return 0

    return run


def _describe(spec: SceneSpec):
    """``(args, scenario) -> 0``: prints ``describe_text``."""

    def run(args, scenario) -> int:
        print(describe_text(scenario, spec), end="")
        return 0

    return run


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``msea-drake`` console script; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    names = _command_names()
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help")):
        argv = [names[0], *argv]  # the default scene's job is the default command.
    if argv[0] not in names and argv[0] not in ("-h", "--help"):
        print(
            f"error: command: {argv[0]}: unknown, it must be one of {', '.join(names)} "
            "(msea-drake --help)",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exit_:  # --help, or a refused option (one line printed).
        return int(exit_.code or 0)
    if args.command == _CAMPAIGN:
        return run_campaign(args)
    if args.command == FALSIFY:
        return run_falsify_command(args)
    if args.command in (ROBOT_SIM, CONTROL):
        return _guarded(args, args.command, load_hardware_scenario, run_hardware)
    jobs = {spec.job.command: spec for spec in scene_specs()}
    if args.command in jobs:
        spec = jobs[args.command]
        return _guarded(args, args.command, _loader(spec), spec.resolve(spec.job.run))
    spec = next(spec for spec in scene_specs() if spec.name == args.which)
    label = args.command if spec.default else f"{args.command} {spec.name}"
    run = _view(spec) if args.command == _VIEW else _describe(spec)
    return _guarded(args, label, _loader(spec), run)


if __name__ == "__main__":
    sys.exit(main())
