"""The ``robot-sim`` and ``control`` subcommands (docs/hardware.md).

``msea-drake robot-sim --scenario S --lcm-url URL --duration T --out DIR``
runs the arm station (``msea_drake.hardware.robot_sim``);
``msea-drake control --scenario S --controller C --lcm-url URL --duration T
--out DIR`` runs the controller (``msea_drake.hardware.control``). Both take
arm scenarios only: the seam is the arm station's.
"""

import argparse
import math
from pathlib import Path

from msea_drake.controllers.registry import CONTROLLER_NAMES, MSEA
from msea_drake.hardware.channels import DEFAULT_EXPIRE_S, DEFAULT_MAX_COMMAND_AGE_S

ROBOT_SIM = "robot-sim"
CONTROL = "control"
#: LCM's default multicast group and port, with ttl=0: the traffic never
#: leaves this host (docs/hardware.md for a robot network).
DEFAULT_LCM_URL = "udpm://239.255.76.67:7667?ttl=0"


def _positive(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: it must be a finite number > 0")
    return value


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scenario",
        default="arm",
        help="arm scenario: a packaged name (arm, arm_clamp, ...) or a YAML path (default arm)",
    )
    parser.add_argument(
        "--lcm-url",
        default=DEFAULT_LCM_URL,
        help=f"DrakeLcm URL (default {DEFAULT_LCM_URL}: ttl=0 keeps it on this host)",
    )
    parser.add_argument(
        "--duration", type=_positive, default=None, help="robot time in s (default: the scenario's)"
    )
    parser.add_argument(
        "--seed", type=int, default=None, help="sensor seed (default: the scenario's)"
    )
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")


def add_hardware_parsers(commands) -> None:
    """Adds ``robot-sim`` and ``control`` to the main CLI's sub-parsers."""
    sim = commands.add_parser(
        ROBOT_SIM,
        help="run the arm's world (plant, person, sensing) as its own process over LCM",
        description=(
            "Publish PANDA_STATUS and MSEA_PERCEPTION every control period and apply the "
            "torque of the newest PANDA_COMMAND (torque mode); brake when commands stop for "
            "longer than --expire-sec. Writes DIR/summary.json."
        ),
    )
    _common(sim)
    sim.add_argument(
        "--lockstep",
        action="store_true",
        help="step only when the command answering the last status arrived (reproducible)",
    )
    sim.add_argument(
        "--expire-sec",
        type=_positive,
        default=DEFAULT_EXPIRE_S,
        help=f"brake when the newest command is older than this (default {DEFAULT_EXPIRE_S} s, "
        "as drake-franka-driver)",
    )
    sim.add_argument(
        "--max-command-age",
        type=_positive,
        default=DEFAULT_MAX_COMMAND_AGE_S,
        help="real time: brake when the newest command answers a status older than this "
        f"(robot s, default {DEFAULT_MAX_COMMAND_AGE_S})",
    )
    sim.add_argument(
        "--name", default="remote", help="the controller's name in the summary (default remote)"
    )
    control = commands.add_parser(
        CONTROL,
        help="run an arm controller as its own process over LCM (Panda messages)",
        description=(
            "Answer every PANDA_STATUS with a PANDA_COMMAND (torque mode) computed from it and "
            "the newest MSEA_PERCEPTION. Writes DIR/loop.json (rate, deadline misses, tick "
            "times, status age, faults)."
        ),
    )
    _common(control)
    control.add_argument(
        "--controller",
        choices=CONTROLLER_NAMES,
        default=MSEA,
        help=f"controller: {', '.join(CONTROLLER_NAMES)} (default {MSEA})",
    )
    control.add_argument(
        "--max-wall",
        type=_positive,
        default=None,
        help="stop after this many wall seconds (default 10 x duration + 30)",
    )


def load_hardware_scenario(args):
    """The arm scenario of ``--scenario`` with ``--seed`` and ``--duration`` applied.

    Raises:
        ValueError: a bad scenario (a ScenarioError names the file or the key),
            or one that fails a check against its model (docs/robot_checks.md).
    """
    from msea_drake.scenes.arm.checks import check_arm_scenario
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    scenario = load_arm_scenario(args.scenario)
    changes = {}
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.duration is not None:
        changes["duration_s"] = args.duration
    scenario = scenario.with_values(changes)
    # Both processes check the scenario before either opens a channel.
    check_arm_scenario(scenario)
    return scenario


def run_hardware(args, scenario) -> int:
    """Runs ``robot-sim`` or ``control`` on a loaded scenario; returns 0.

    The command line's guard (``msea_drake.cli``) turns any failure into one
    line and an exit code.
    """
    if args.command == ROBOT_SIM:
        from msea_drake.hardware.robot_sim import run_robot_sim

        mode = "lockstep" if args.lockstep else "real time"
        summary = run_robot_sim(
            scenario,
            lcm_url=args.lcm_url,
            duration_s=scenario.duration_s,
            out_dir=args.out,
            lockstep=args.lockstep,
            expire_s=args.expire_sec,
            max_command_age_s=args.max_command_age,
            name=args.name,
            on_ready=lambda: print(f"robot-sim: ready on {args.lcm_url} ({mode})", flush=True),
        )
        station = summary["station"]
        print(
            f"robot-sim: {station['commands_received']} commands, braked "
            f"{station['braked_s']:.3f} s; wrote {args.out / 'summary.json'}"
        )
        return 0
    from msea_drake.hardware.control import run_control

    record = run_control(
        scenario,
        args.controller,
        lcm_url=args.lcm_url,
        duration_s=scenario.duration_s,
        out_dir=args.out,
        max_wall_s=args.max_wall,
        on_ready=lambda: print(f"control: {args.controller} ready on {args.lcm_url}", flush=True),
    )
    print(
        f"control: {record['ticks']} ticks, {record['deadline_misses']} deadline "
        f"misses; wrote {args.out / 'loop.json'}"
    )
    return 0
