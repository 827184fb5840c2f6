"""``msea-drake campaign``: randomised scenarios on a Dask cluster.

``add_campaign_parser(subparsers)`` adds the sub-command to the main CLI and
``run_campaign(args)`` runs it::

    msea-drake campaign --scene slider --samples 200 --seed 1 --duration 3.2 \\
        [--vary spread.yaml] [--controllers IC,SEA,MSEA] \\
        [--workers 2 | --scheduler tcp://host:8786 | --serial] --out out/campaign [--resume]

Finished samples are written to ``--out`` as they complete
(``msea_drake.campaign.store``); Ctrl-C, SIGTERM or a lost scheduler stop
the campaign with one line on stderr, and the same command with
``--resume`` runs only what is missing.
"""

import argparse
import logging
import shlex
import signal
import sys
import threading
from pathlib import Path

from msea_drake.campaign.engine import (
    CTRL_C,
    LOST_SCHEDULER,
    EngineResult,
    Stop,
    default_workers,
    run_samples,
)
from msea_drake.campaign.sampling import draw_samples, load_case_bases, load_spread
from msea_drake.campaign.store import ResultStore, StoreError, manifest_for
from msea_drake.campaign.summary import write_outputs
from msea_drake.controllers.registry import CONTROLLER_NAMES
from msea_drake.scenes.registry import (
    check_controllers,
    default_scene,
    get_scene,
    scene_specs,
    scene_spread,
)


def _controllers_help() -> str:
    """``--controllers``' help: the table's controllers, each scene's and its defaults.

    Derived from the controller table (``msea_drake.controllers.registry``)
    and the scene rows (``msea_drake.scenes.registry``), whose defaults are
    the campaigns' (``CampaignSpec.campaign_controllers``; a test holds them
    equal).
    """
    scenes = []
    for spec in scene_specs():
        offered, default = tuple(spec.get("controllers")), tuple(spec.get("default_controllers"))
        shown = "all" if default == offered else ",".join(default)
        scenes.append(f"{spec.name} {','.join(offered)} (default {shown})")
    return (
        f"comma-separated subset of the controllers {','.join(CONTROLLER_NAMES)} that the "
        f"scene offers: {'; '.join(scenes)}"
    )


def add_campaign_parser(subparsers) -> argparse.ArgumentParser:
    """Adds ``campaign`` to the main CLI's sub-parsers; returns its parser."""
    parser = subparsers.add_parser(
        "campaign",
        help="run many randomised scenarios (Dask) and write results.parquet, summary.json, "
        "pareto.png and violations.csv",
        description=(
            "Draws N scenarios from a spread (--vary, default: the scene's documented one), "
            "simulates each controller on each, and summarises peak force, tracking, invariant "
            "violations and ISO/TS 15066 limits. Results depend only on --seed and the spread, "
            "not on the number of workers."
        ),
    )
    default = default_scene().name
    parser.add_argument(
        "--scene",
        default=default,
        help=f"scene to simulate: {' or '.join(s.name for s in scene_specs())} (default {default})",
    )
    parser.add_argument("--samples", type=int, default=None, help="number of scenarios N")
    parser.add_argument("--seed", type=int, default=0, help="campaign seed S (default 0)")
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        help="simulated time per run in s (default: pi on slider, the scenario's on arm)",
    )
    parser.add_argument("--vary", type=Path, default=None, help="spread YAML (default: built in)")
    parser.add_argument(
        "--spread",
        default=None,
        help="a named spread of the scene instead of its default (arm: hard_cases, the "
        "transient, whole-body, clamp, push and hover cases; see --show-spread)",
    )
    parser.add_argument(
        "--scenario",
        type=Path,
        default=None,
        help="base scenario YAML (default: the scene's: "
        f"{', '.join(spec.scenarios[0] for spec in scene_specs())})",
    )
    parser.add_argument("--controllers", default=None, help=_controllers_help())
    parser.add_argument(
        "--runs-per-task",
        type=int,
        default=1,
        help="runs (one controller on one sample) per Dask task (default 1; the results do not "
        "depend on it)",
    )
    engine = parser.add_mutually_exclusive_group()
    engine.add_argument(
        "--workers",
        type=int,
        default=None,
        help=f"local single-threaded worker processes (default: the cores, {default_workers()})",
    )
    engine.add_argument(
        "--scheduler", default=None, help="address of a running Dask scheduler, tcp://host:port"
    )
    engine.add_argument("--serial", action="store_true", help="run in this process, no Dask")
    parser.add_argument("--out", type=Path, default=None, help="output folder")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue the campaign stored in --out (same arguments): run only the samples "
        "not finished there",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--show-spread", action="store_true", help="print the spread as YAML and exit"
    )
    return parser


def prepare_campaign(args):
    """(scene, base scenario, spread, controllers) from the arguments.

    For a spread with cases, the base is a mapping case name -> that case's
    base scenario (the case's own file; ``--scenario`` is refused there).

    Raises:
        ValueError: on a bad scene, controller, scenario, spread or count.
    """
    if not args.show_spread:
        if args.samples is None or args.out is None:
            raise ValueError("--samples and --out are required")
        if args.samples < 1:
            raise ValueError(f"--samples = {args.samples} is out of range: it must be >= 1")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers = {args.workers} is out of range: it must be >= 1")
    scene = get_scene(args.scene)
    if args.runs_per_task < 1:
        raise ValueError(f"--runs-per-task = {args.runs_per_task} is out of range: it must be >= 1")
    names = scene.campaign_controllers if args.controllers is None else args.controllers.split(",")
    controllers = check_controllers(scene, names)
    spread_name = getattr(args, "spread", None)
    if spread_name is not None and args.vary is not None:
        raise ValueError("--spread and --vary are exclusive: give one spread")
    spread = scene_spread(scene, spread_name)
    if args.vary is not None:
        spread = load_spread(args.vary, default=scene.default_spread)
    duration_s = scene.default_duration_s if args.duration is None else args.duration
    if spread.cases:
        if args.scenario is not None:
            raise ValueError(
                "--scenario is not allowed with a spread that has cases: each case names its "
                f"own base scenario ({', '.join(spread.cases)})"
            )
        return scene, load_case_bases(spread, scene.load_scenario, duration_s), spread, controllers
    base = scene.load_scenario(args.scenario)
    if duration_s is not None:
        base = base.with_values({"duration_s": duration_s})
    return scene, base, spread, controllers


def base_duration(base):
    """The simulated seconds per run: a number, or case -> seconds for a spread with cases."""
    if isinstance(base, dict):
        return {name: scenario.duration_s for name, scenario in base.items()}
    return base.duration_s


#: Exit codes of a stopped campaign, by reason.
STOP_EXIT_CODES = {CTRL_C: 130, "SIGTERM": 143, LOST_SCHEDULER: 1}


def _raise_stop(signum, frame):
    raise Stop(signal.Signals(signum).name)


def run_campaign(args) -> int:
    """Runs ``msea-drake campaign`` (see the module docstring); returns the exit code."""
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _raise_stop)
    try:
        return _run_campaign(args)
    except KeyboardInterrupt as interrupt:  # before or after the runs
        reason = getattr(interrupt, "reason", CTRL_C)
        print(
            f"msea-drake campaign: stopped ({reason}); the finished samples are in {args.out}, "
            "the same command with --resume runs the others",
            file=sys.stderr,
        )
        return STOP_EXIT_CODES.get(reason, 130)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _error(message) -> int:
    print(f"msea-drake campaign: error: {message}", file=sys.stderr)
    return 2


def _run_campaign(args) -> int:
    try:
        scene, base, spread, controllers = prepare_campaign(args)
    except ValueError as error:
        return _error(error)
    if args.show_spread:
        import yaml

        print(yaml.safe_dump(spread.to_data(), sort_keys=False), end="")
        return 0
    try:
        samples = draw_samples(base, spread, args.samples, args.seed, scene.check_sample)
        manifest = manifest_for(
            scene.name,
            args.seed,
            base_duration(base),
            controllers,
            spread.to_data(),
            base,
            args.samples,
        )
        store = ResultStore(args.out, manifest, resume=args.resume)
        store.check_samples(samples)
    except (ValueError, StoreError) as error:
        return _error(error)
    refused = sum(sample.refused_draws for sample in samples)
    stored = {index: store.done[index] for index in store.done if index < len(samples)}
    todo = [sample for sample in samples if sample.index not in stored]
    duration = base_duration(base)
    print(
        f"campaign: scene {scene.name}, {len(samples)} samples (seed {args.seed}, "
        f"{refused} refused draws redrawn), controllers {','.join(controllers)}, "
        + (
            f"{duration:.3f} s each"
            if not isinstance(duration, dict)
            else "cases " + ", ".join(f"{name} {value:.3f} s" for name, value in duration.items())
        )
        + (f"; {len(stored)} finished in {args.out}, {len(todo)} to run" if args.resume else ""),
        flush=True,
    )
    if not args.serial:
        _quiet_dask_logs()
    by_index = {sample.index: sample for sample in samples}
    try:
        if todo:
            result = run_samples(
                scene.run_sample,
                todo,
                controllers,
                serial=args.serial,
                workers=args.workers,
                scheduler=args.scheduler,
                progress=None if args.no_progress else sys.stderr,
                runs_per_task=args.runs_per_task,
                on_sample=lambda index, records: store.add(by_index[index], records),
            )
        else:
            result = EngineResult([], [], False, {"kind": "none", "workers": 0, "run_s": 0.0})
    except OSError as error:  # the scheduler cannot be reached
        store.flush()
        return _error(f"--scheduler {args.scheduler}: {type(error).__name__}: {error}")
    finally:
        store.flush()
    result = _with_stored(result, stored, controllers)
    from msea_drake.run_records import invariants_available

    campaign = {
        "scene": scene.name,
        "samples_requested": len(samples),
        "seed": args.seed,
        "duration_s": duration,
        "controllers": list(controllers),
        "spread": spread.to_data(),
        "invariants_checked": invariants_available(),
        "command": _command(args, duration, controllers),
        "resumed_samples": len(stored),
    }
    summary = write_outputs(args.out, samples, result, campaign, controllers)
    if result.interrupted:
        print(
            f"msea-drake campaign: stopped ({result.stopped}) after "
            f"{len(result.completed)}/{len(samples)} samples; they are in {args.out}, the same "
            "command with --resume runs the others",
            file=sys.stderr,
        )
        return STOP_EXIT_CODES.get(result.stopped, 130)
    _print_summary(summary, args.out)
    return 0


def _quiet_dask_logs() -> None:
    """Silences Dask's loggers below CRITICAL.

    Its INFO lines (workers starting and closing) would break the bar, and a
    lost scheduler or worker is reported by the campaign in one line (or an
    error row), not by the client's reconnect tracebacks. Dask's logging
    configuration sets the level of some child loggers itself
    (``distributed.client``), so each is set after it is applied.
    """
    import distributed  # noqa: F401  (applies Dask's logging configuration)

    for name in [*logging.root.manager.loggerDict, "distributed"]:
        if name == "distributed" or name.startswith("distributed."):
            logging.getLogger(name).setLevel(logging.CRITICAL)


def _with_stored(result: EngineResult, stored: dict, controllers) -> EngineResult:
    """The engine's result with the samples read back from the output folder."""
    if not stored:
        return result
    order = {name: position for position, name in enumerate(controllers)}
    done = {index: records for index, records in stored.items()}
    for record in result.records:
        done.setdefault(record["sample"], [])
    fresh: dict[int, list] = {}
    for record in result.records:
        fresh.setdefault(record["sample"], []).append(record)
    done.update(fresh)
    records = [
        record
        for index in sorted(done)
        for record in sorted(done[index], key=lambda record: order[record["controller"]])
    ]
    engine = {**result.engine, "resumed_samples": len(stored)}
    return EngineResult(records, sorted(done), result.interrupted, engine, result.stopped)


def _command(args, duration_s: float, controllers) -> str:
    """The canonical command line of this campaign (for summary.json)."""
    words = ["msea-drake", "campaign", "--scene", args.scene, "--samples", str(args.samples)]
    words += ["--seed", str(args.seed)]
    if not isinstance(duration_s, dict):
        words += ["--duration", repr(duration_s)]
    elif args.duration is not None:
        words += ["--duration", repr(args.duration)]
    spread_name = getattr(args, "spread", None)
    for option, value in (
        ("--spread", spread_name),
        ("--vary", args.vary),
        ("--scenario", args.scenario),
    ):
        if value is not None:
            words += [option, str(value)]
    words += ["--controllers", ",".join(controllers), "--out", str(args.out)]
    return shlex.join(words)


def _print_summary(summary: dict, out_dir: Path) -> None:
    campaign = summary["campaign"]
    engine = campaign["engine"]
    print(
        f"{campaign['samples_completed']}/{campaign['samples_requested']} samples in "
        f"{engine.get('run_s', 0.0):.1f} s on {engine['workers']} worker(s) ({engine['kind']})"
        + (" - interrupted, partial results" if campaign["interrupted"] else "")
    )
    if not campaign["invariants_checked"]:
        print("invariants: msea_drake.invariants is not installed, no violations checked")
    header = f"{'controller':<10} {'ok':>5} {'errors':>6} {'peak F median':>14} "
    header += f"{'free RMSE median':>17} {'ISO within':>10} {'violations':>10}"
    print(header)
    for name, entry in summary["controllers"].items():
        force = entry["metrics"].get("peak_interaction_force_N", {}).get("median")
        rmse = entry["metrics"].get("tracking_rmse_free_m", {}).get("median")
        iso = entry["iso15066"]["fraction_within"]
        print(
            f"{name:<10} {entry['ok']:>5} {entry['errors']:>6} "
            f"{_number(force, '.2f', ' N'):>14} {_number(rmse, '.3f', ' m'):>17} "
            f"{_number(iso, '.1%'):>10} {entry['violations']['total']:>10}"
        )
    if summary.get("cases"):
        from msea_drake.campaign.summary import case_table_markdown

        print(case_table_markdown(summary["cases"]), end="")
    for label, entry in summary["dominance"].items():
        if entry["samples"]:
            print(f"{label}: {entry['fraction']:.1%} of {entry['samples']} samples")
    print(f"wrote {out_dir}/results.parquet, summary.json, pareto.png, violations.csv")


def _number(value, spec: str, unit: str = "") -> str:
    return "-" if value is None else f"{value:{spec}}{unit}"
