"""Command line: ``msea-drake [paper|describe|view] ...``.

Every bad input (an option value, a scenario file, a scenario value) ends the
command with exit code 2 and one line on stderr,
``error: <key path or file>: <value>: <what is allowed>``, and never with a
traceback; ``--debug`` shows the traceback as well. Any other failure exits
with code 1 and one ``error:`` line.
"""

import argparse
import math
import sys
import traceback
from pathlib import Path

from msea_drake.campaign.cli import add_campaign_parser, run_campaign
from msea_drake.controllers.registry import MSEA
from msea_drake.scenes.arm.scenario import ARM_CONTROLLER_NAMES, ARM_DEFAULT_CONTROLLERS
from msea_drake.scenes.registry import SCENE_NAMES
from msea_drake.scenes.slider.scenario import CONTROLLER_NAMES, load_scenario

#: Exit code of a refused input (argparse's own convention).
EXIT_BAD_INPUT = 2
#: Exit code of a run that failed for another reason.
EXIT_FAILURE = 1

_CONTROLLER_NAMES = CONTROLLER_NAMES
_COMMANDS = ("paper", "view", "describe", "campaign", "arm")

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


def _controllers(text: str, allowed: tuple[str, ...] = _CONTROLLER_NAMES) -> tuple[str, ...]:
    names = tuple(name.strip().upper() for name in text.split(",") if name.strip())
    for name in names:
        if name not in allowed:
            raise argparse.ArgumentTypeError(
                f"{name!r}: must be a comma-separated subset of {','.join(allowed)}"
            )
    if not names:
        raise argparse.ArgumentTypeError(f"{text!r}: must name at least one of {','.join(allowed)}")
    return names


_ARM_CONTROLLER_NAMES = ARM_CONTROLLER_NAMES


def _arm_controllers(text: str) -> tuple[str, ...]:
    return _controllers(text, _ARM_CONTROLLER_NAMES)


def _add_scenario_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scenario", type=Path, default=None, help="scenario YAML (default: the paper's)"
    )
    parser.add_argument("--seed", type=_seed, default=None, help="sensor-noise seed (>= 0)")
    parser.add_argument(
        "--duration",
        type=_positive,
        default=None,
        help="simulated time in s (> 0; default: 4 pi)",
    )


def _add_debug_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--debug", action="store_true", help="show the traceback of an error as well"
    )


def _scenario(args, load=load_scenario):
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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (also used for --help in the docs)."""
    parser = _Parser(
        prog="msea-drake",
        description=(
            "Multi-stage energy-aware impedance control (MSEA) on Drake: run the paper's "
            "Section V comparison of IC, SEA and MSEA."
        ),
    )
    commands = parser.add_subparsers(dest="command", parser_class=_Parser)
    paper = commands.add_parser(
        "paper",
        help="run IC, SEA and MSEA; write summary.json, figures and replay.html (default)",
        description=(
            "Simulate the scenario (default: the paper's Section V) with IC, SEA and MSEA, "
            "print the comparison table and the paper's claims, and write into --out: "
            "summary.json (metrics and claims), the figures of Figs. 8-12 and the safety "
            "metric, and replay.html, a self-contained Meshcat replay of the MSEA run that "
            "opens from disk. The replay is recorded without a server; use --meshcat for a "
            "live viewer."
        ),
    )
    paper.add_argument("--out", type=Path, default=Path("out/paper"), help="output folder")
    paper.add_argument(
        "--controllers",
        type=_controllers,
        default=_CONTROLLER_NAMES,
        help=f"comma-separated subset of {','.join(_CONTROLLER_NAMES)}",
    )
    paper.add_argument("--no-replay", action="store_true", help="skip replay.html")
    paper.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    paper.add_argument(
        "--meshcat",
        action="store_true",
        help="show the MSEA run in a live Meshcat, print its URL and keep it open until Ctrl-C",
    )
    _add_scenario_options(paper)
    _add_debug_option(paper)
    view = commands.add_parser(
        "view",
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
        default="slider",
        choices=SCENE_NAMES,
        help="the scene to view: slider (the paper's, default) or arm (--scenario then "
        "names an arm scenario)",
    )
    view.add_argument("--host", default="localhost", help="Meshcat host ('*': all interfaces)")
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
        "--controller", choices=_CONTROLLER_NAMES, default=MSEA, help="controller to start with"
    )
    view.add_argument(
        "--max-wall", type=_positive, default=None, help="stop after this many wall seconds"
    )
    _add_scenario_options(view)
    _add_debug_option(view)
    describe = commands.add_parser(
        "describe",
        help="print the validated scenario as YAML (paste it into a scenario file)",
        description=(
            "Print every value of the validated scenario as YAML that can be pasted into a "
            "scenario file, followed by the derived quantities as comments."
        ),
    )
    describe.add_argument(
        "which",
        nargs="?",
        default="slider",
        choices=SCENE_NAMES,
        help="the scene whose scenario to describe: slider (default) or arm",
    )
    _add_scenario_options(describe)
    _add_debug_option(describe)
    add_campaign_parser(commands)
    _add_arm_parser(commands)
    return parser


def _add_arm_parser(commands) -> None:
    """``msea-drake arm``: IC, SEA and MSEA on the 7-DOF arm."""
    arm = commands.add_parser(
        "arm",
        help="run IC, SEA and MSEA on the 7-DOF Panda with a human hand; write the results",
        description=(
            "Simulate the arm scenario (default: msea_drake/scenarios/arm.yaml): a Panda "
            "sweeping its TCP through where a human hand reaches in, with IC, SEA and MSEA "
            "along the predicted contact direction u. Print a table and write into --out: "
            "summary.json (the paper job's metrics, the closing speed and effective mass at "
            "contact, per contact the ISO/TS 15066 body region, its transient force limit "
            "and the impact model), the figures, and replay.html (MSEA run, opens offline)."
        ),
    )
    arm.add_argument("--out", type=Path, default=Path("out/arm"), help="output folder")
    arm.add_argument(
        "--contact",
        choices=("hydroelastic", "point"),
        default=None,
        help="contact model (default: the scenario's, hydroelastic with point fallback)",
    )
    arm.add_argument(
        "--controllers",
        type=_arm_controllers,
        default=ARM_DEFAULT_CONTROLLERS,
        help=(
            f"comma-separated subset of {','.join(_ARM_CONTROLLER_NAMES)} "
            f"(default {','.join(ARM_DEFAULT_CONTROLLERS)})"
        ),
    )
    arm.add_argument(
        "--scenario", type=Path, default=None, help="arm scenario YAML (default: arm.yaml)"
    )
    arm.add_argument("--seed", type=_seed, default=None, help="sensor-noise seed (>= 0)")
    arm.add_argument(
        "--duration", type=_positive, default=None, help="simulated time in s (default: 6)"
    )
    arm.add_argument("--no-replay", action="store_true", help="skip replay.html")
    arm.add_argument("--no-figures", action="store_true", help="skip the figures")
    _add_debug_option(arm)


def _arm_scenario(args):
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    return _scenario(args, load=load_arm_scenario)


def _guarded(args, label: str, load_scenario, run) -> int:
    """Loads the scenario, then runs; every failure is one line and an exit code.

    Args:
        args: the parsed arguments (``args.debug`` adds the traceback).
        label: the command's name in the error line.
        load_scenario: ``args -> scenario``; InputError or ValueError there
            (a ScenarioError names the file or the key path) is bad input.
        run: ``(args, scenario) -> exit code``.

    Returns:
        run's code, EXIT_BAD_INPUT, 130 on Ctrl-C, or EXIT_FAILURE.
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
    except Exception as error:
        if args.debug:
            traceback.print_exc()
        message = " ".join(str(error).split()) or "no message"
        print(f"error: {label}: {type(error).__name__}: {message}", file=sys.stderr)
        return EXIT_FAILURE


def _run_arm_view(args, scenario) -> int:
    """``msea-drake view arm``."""
    from msea_drake.scenes.arm.viewer import ArmLiveViewer

    viewer = ArmLiveViewer(
        scenario, args.controller, host=args.host, port=args.port, realtime_rate=args.rate
    )
    viewer.run(max_wall_s=args.max_wall)
    return 0


def _run_arm(args, scenario) -> int:
    """``msea-drake arm``."""
    from msea_drake.scenes.arm.job import run_arm

    contact = args.contact
    if contact == "hydroelastic":
        contact = "hydroelastic_with_fallback"
    run_arm(
        scenario,
        args.out,
        controllers=args.controllers,
        contact_model=contact,
        replay=not args.no_replay,
        figures=not args.no_figures,
    )
    return 0


def describe_text(scenario) -> str:
    """The ``describe`` output: the scenario's YAML and derived values as comments."""
    from msea_drake.config import scenario_to_yaml

    robot = scenario.stack_config().robot
    msea = scenario.msea
    derived = [
        f"a_m = F_m / m_R = {robot.max_acceleration_m_per_s2!r} m/s^2 (eq. 8)",
        f"H(0) = s(0)^2 / 2 = {msea.initial_tank_energy_J!r} J (tank capacity "
        f"{msea.tank_capacity_J!r} J)",
        f"range cap (readings beyond d_P) = {scenario.estimator.range_cap_m!r} m",
        f"estimator max_sample_age_s = {scenario.estimator.max_sample_age_s!r} s",
    ]
    if hasattr(scenario.robot, "model_config"):  # an arm: what its model says
        from msea_drake.scenes.arm.world import make_arm_control_plant

        info = make_arm_control_plant(scenario.robot.model_config()).info
        derived += [
            f"joints = {', '.join(info.joint_names)}",
            f"torque limits = {[float(v) for v in info.torque_limits_N_m]} N m",
        ]
    header = f"# msea-drake scenario {scenario.name!r}: every validated value\n"
    return (
        header
        + scenario_to_yaml(scenario)
        + "# derived, not scenario keys:\n"
        + "".join(f"#   {line}\n" for line in derived)
    )


def _run(args, scenario) -> int:
    if args.command == "describe":
        print(describe_text(scenario), end="")
        return 0
    if args.command == "view":
        from msea_drake.scenes.slider.viewer import LiveViewer

        viewer = LiveViewer(
            scenario,
            args.controller,
            host=args.host,
            port=args.port,
            realtime_rate=args.rate,
        )
        viewer.run(max_wall_s=args.max_wall)
        return 0
    from msea_drake.scenes.slider.job import run_paper

    meshcat = None
    if args.meshcat:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
        print(f"Meshcat (live): {meshcat.web_url()}", flush=True)
    run_paper(
        scenario,
        args.out,
        controllers=args.controllers,
        replay=not args.no_replay,
        figures=not args.no_figures,
        meshcat=meshcat,
    )
    if meshcat is not None:
        import time

        print(f"Meshcat still serving at {meshcat.web_url()} (Ctrl-C to quit)", flush=True)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``msea-drake`` console script; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or (argv[0] not in _COMMANDS and argv[0] not in ("-h", "--help")):
        argv = ["paper", *argv]  # paper is the default command.
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exit_:  # --help, or a refused option (one line printed).
        return int(exit_.code or 0)
    if args.command == "campaign":
        return run_campaign(args)
    if args.command == "arm":
        return _guarded(args, "arm", _arm_scenario, _run_arm)
    if args.command == "view" and args.which == "arm":
        return _guarded(args, "view arm", _arm_scenario, _run_arm_view)
    if args.command == "describe" and args.which == "arm":
        return _guarded(args, "describe arm", _arm_scenario, _run)
    return _guarded(args, args.command, _scenario, _run)


if __name__ == "__main__":
    sys.exit(main())
