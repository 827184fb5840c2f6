"""``msea-drake falsify``: the command line of ``msea_drake.campaign.falsify``.

::

    msea-drake falsify --scene {slider,arm} --objective NAME --budget N --seed S --out DIR
        [--spread NAME | --vary FILE] [--scenario FILE] [--duration T]
        [--workers W | --scheduler ADDR | --serial] [--resume] [--sampler {tpe,cmaes,random}]
        [--no-random-baseline] [--no-progress]

Bad input (an unknown objective, a budget below 1, a ``--resume`` of another
study) is one line on stderr and exit 2, with the study left as it was.
"""

import argparse
import sys
from pathlib import Path

from msea_drake.campaign.engine import default_workers, start_local_cluster
from msea_drake.campaign.falsify import OBJECTIVES, SAMPLERS, run_falsify
from msea_drake.campaign.sampling import load_case_bases, load_spread
from msea_drake.controllers.registry import IC, MSEA
from msea_drake.scenes.registry import default_scene, get_scene, scene_specs, scene_spread

FALSIFY = "falsify"


def add_falsify_parser(subparsers) -> argparse.ArgumentParser:
    """Adds ``falsify`` to the main CLI's sub-parsers; returns its parser."""
    parser = subparsers.add_parser(
        FALSIFY,
        help=f"search the campaign's space for the worst scenario for {MSEA} against {IC} "
        "(optuna) and write it out",
        description=(
            "Search the spread's ranges with optuna (TPE, CMA-ES or random) for the scenario "
            f"that maximises an objective; each evaluation runs {IC} and {MSEA} on one "
            "proposed scenario. Write falsify.json, the worst scenarios as YAML files that "
            "rerun to the same value, and convergence.png, with a random-draw baseline at the "
            "same budget."
        ),
    )
    default = default_scene().name
    parser.add_argument(
        "--scene",
        default=default,
        help=f"scene: {' or '.join(s.name for s in scene_specs())} (default {default})",
    )
    parser.add_argument(
        "--objective",
        required=True,
        action="append",
        help="what to maximise; several (repeated, or joined by commas) make the study"
        " multi-objective and the output its Pareto set: "
        + "; ".join(f"{name} ({objective.formula})" for name, objective in OBJECTIVES.items()),
    )
    parser.add_argument("--budget", type=int, required=True, help="evaluations N (>= 1)")
    parser.add_argument("--seed", type=int, default=0, help="search seed S (default 0)")
    parser.add_argument("--out", type=Path, required=True, help="output folder (the study)")
    parser.add_argument("--spread", default=None, help="a named spread of the scene")
    parser.add_argument("--vary", type=Path, default=None, help="spread YAML (the search bounds)")
    parser.add_argument("--scenario", type=Path, default=None, help="base scenario YAML")
    parser.add_argument(
        "--case",
        default=None,
        help="with a spread that has cases (e.g. --spread hard_cases): the case searched, on"
        " its own base scenario and its parameters",
    )
    parser.add_argument("--duration", type=float, default=None, help="simulated time per run in s")
    engine = parser.add_mutually_exclusive_group()
    engine.add_argument(
        "--workers",
        type=int,
        default=None,
        help=f"local worker processes (default: the cores, {default_workers()})",
    )
    engine.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    engine.add_argument("--serial", action="store_true", help="run in this process, no Dask")
    parser.add_argument(
        "--resume", action="store_true", help="continue the study in --out to the new budget"
    )
    parser.add_argument("--sampler", choices=SAMPLERS, default="tpe", help="default tpe")
    parser.add_argument(
        "--no-random-baseline",
        action="store_true",
        help="skip the random draws at the same budget (falsify.json then has none)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress line")
    return parser


def _error(message) -> int:
    print(f"msea-drake falsify: error: {message}", file=sys.stderr)
    return 2


def run_falsify_command(args) -> int:
    """Runs ``msea-drake falsify``; returns the exit code."""
    try:
        scene = get_scene(args.scene)
        if args.spread is not None and args.vary is not None:
            raise ValueError("--spread and --vary are exclusive: give one spread")
        spread = scene_spread(scene, args.spread)
        if args.vary is not None:
            spread = load_spread(args.vary, default=scene.default_spread)
        if spread.cases and args.case in spread.cases:
            if args.scenario is not None:
                raise ValueError("--scenario and --case are exclusive: the case names its base")
            base = load_case_bases(spread, scene.load_scenario)[args.case]
        else:
            # A missing or unknown case is refused with the cases listed.
            base = scene.load_scenario(args.scenario)
        duration_s = scene.default_duration_s if args.duration is None else args.duration
        if duration_s is not None:
            base = base.with_values({"duration_s": duration_s})
        if args.workers is not None and args.workers < 1:
            raise ValueError(f"--workers = {args.workers} is out of range: it must be >= 1")
    except ValueError as error:
        return _error(error)
    client = cluster = None
    try:
        if not args.serial:
            from distributed import Client

            if args.scheduler is not None:
                client = Client(args.scheduler)
            else:
                cluster = start_local_cluster(args.workers or default_workers())
                client = Client(cluster)
        result = run_falsify(
            scene_spec=scene,
            base=base,
            spread=spread,
            objective=args.objective,
            budget=args.budget,
            seed=args.seed,
            out_dir=args.out,
            sampler=args.sampler,
            resume=args.resume,
            random_baseline=not args.no_random_baseline,
            client=client,
            progress=None if args.no_progress else sys.stderr,
            case=args.case,
        )
    except ValueError as error:
        return _error(error)
    except OSError as error:
        return _error(f"{type(error).__name__}: {error}")
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    if "pareto" in result:
        print(
            f"falsify: {result['evaluations']} evaluations of {', '.join(result['objectives'])} "
            f"({result['sampler']}): a Pareto set of {len(result['pareto'])} "
            f"(pareto_K.yaml); wrote {Path(args.out) / 'falsify.json'}"
        )
        return 0
    worst = result["worst"][0] if result["worst"] else None
    baseline = result["random_baseline"]["worst_value"]
    print(
        f"falsify: {result['evaluations']} evaluations of {result['objective']} "
        f"({result['sampler']}): worst {worst['value']:.4g} ({worst['scenario_file']})"
        + (f", random draws {baseline:.4g}" if baseline is not None else "")
        + f"; wrote {Path(args.out) / 'falsify.json'}"
    )
    return 0
