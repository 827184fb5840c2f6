"""Command line: ``msea-drake [paper|describe|view] ...``."""

import argparse
import sys
from pathlib import Path

from msea_drake.campaign.cli import add_campaign_parser, run_campaign
from msea_drake.scenario import CONTROLLER_NAMES, load_scenario


def _controllers(text: str) -> tuple[str, ...]:
    names = tuple(name.strip().upper() for name in text.split(",") if name.strip())
    for name in names:
        if name not in CONTROLLER_NAMES:
            raise argparse.ArgumentTypeError(
                f"controller {name!r} is not one of {', '.join(CONTROLLER_NAMES)}"
            )
    if not names:
        raise argparse.ArgumentTypeError("at least one controller is needed")
    return names


def _add_scenario_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scenario", type=Path, default=None, help="scenario YAML (default: the paper's)"
    )
    parser.add_argument("--seed", type=int, default=None, help="sensor-noise seed")
    parser.add_argument(
        "--duration", type=float, default=None, help="simulated time in s (default: 4 pi)"
    )


def _scenario(args):
    scenario = load_scenario(args.scenario)
    changes = {}
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.duration is not None:
        changes["duration_s"] = args.duration
    return scenario.with_values(changes)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (also used for --help in the docs)."""
    parser = argparse.ArgumentParser(
        prog="msea-drake",
        description=(
            "Multi-stage energy-aware impedance control (MSEA) on Drake: run the paper's "
            "Section V comparison of IC, SEA and MSEA."
        ),
    )
    commands = parser.add_subparsers(dest="command")
    paper = commands.add_parser(
        "paper",
        help="run IC, SEA and MSEA; write summary.json, figures and replay.html (default)",
    )
    paper.add_argument("--out", type=Path, default=Path("out/paper"), help="output folder")
    paper.add_argument(
        "--controllers",
        type=_controllers,
        default=CONTROLLER_NAMES,
        help="comma-separated subset of IC,SEA,MSEA",
    )
    paper.add_argument("--no-replay", action="store_true", help="skip replay.html")
    paper.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    paper.add_argument(
        "--meshcat",
        action="store_true",
        help="show the MSEA run in a live Meshcat, print its URL and keep it open until Ctrl-C",
    )
    _add_scenario_options(paper)
    view = commands.add_parser(
        "view",
        help="run a scenario live in Meshcat with sliders and buttons, until Ctrl-C",
    )
    view.add_argument(
        "which",
        nargs="?",
        default="paper",
        choices=("paper",),
        help="the scenario to view (default: paper; see also --scenario)",
    )
    view.add_argument("--host", default="localhost", help="Meshcat host ('*': all interfaces)")
    view.add_argument("--port", type=int, default=None, help="Meshcat port (default: 7000+)")
    view.add_argument(
        "--rate", type=float, default=1.0, help="real-time rate (0: as fast as possible)"
    )
    view.add_argument(
        "--controller", choices=CONTROLLER_NAMES, default="MSEA", help="controller to start with"
    )
    view.add_argument(
        "--max-wall", type=float, default=None, help="stop after this many wall seconds"
    )
    _add_scenario_options(view)
    describe = commands.add_parser("describe", help="print the scenario and the core's parameters")
    _add_scenario_options(describe)
    add_campaign_parser(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``msea-drake`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help")):
        argv = ["paper", *argv]
    args = parser.parse_args(argv)
    if args.command == "campaign":
        return run_campaign(args)
    try:
        scenario = _scenario(args)
    except ValueError as error:
        parser.error(str(error))
    if args.command == "describe":
        import dataclasses

        for field in dataclasses.fields(scenario):
            print(f"{field.name}: {getattr(scenario, field.name)}")
        print(f"metric: {scenario.metric}")
        return 0
    if args.command == "view":
        from msea_drake.viewer import LiveViewer

        viewer = LiveViewer(
            scenario,
            args.controller,
            host=args.host,
            port=args.port,
            realtime_rate=args.rate,
        )
        viewer.run(max_wall_s=args.max_wall)
        return 0
    from msea_drake.paper import run_paper

    meshcat = None
    if args.meshcat:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
        print(f"Meshcat: {meshcat.web_url()}", flush=True)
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


if __name__ == "__main__":
    sys.exit(main())
