"""summary.json and the printed report of the jobs (paper, arm, campaign).

JSON has no NaN or infinity and no numpy types: every job's summary goes
through :func:`jsonable` before it is written.
"""

import json
import math
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np


def jsonable(value):
    """``value`` with non-finite floats as None and numpy values as Python ones, recursively.

    Dict keys become strings (as ``json`` writes them anyway).
    """
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(key): jsonable(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(item) for item in value]
    return value


def write_summary_json(path: Path, summary: dict) -> Path:
    """Writes ``jsonable(summary)`` as indented JSON to ``path``; returns the path."""
    path = Path(path)
    path.write_text(json.dumps(jsonable(summary), indent=2) + "\n")
    return path


def print_job_report(summary: dict, table: str, printer) -> None:
    """Prints a job's comparison table, its claims (n/a when None; with holds
    or FAILS where the summary has ``claims_hold``) and the claims note."""
    printer(table)
    held = summary.get("claims_hold") or {}
    verdicts = {True: " (holds)", False: " (FAILS)", None: ""}
    for key, value in summary["claims"].items():
        verdict = verdicts[held.get(key)]
        printer(f"{key}: {'n/a' if value is None else f'{value:.3f}'}{verdict}")
    if summary["claims_note"]:
        printer(f"note: {summary['claims_note']}")


def run_controllers(controllers, run_one, duration_s: float, printer) -> tuple[dict, dict]:
    """Runs one simulation per controller, in order, printing each wall time.

    Args:
        controllers: the controller names.
        run_one: ``run_one(name) -> (log, metrics)``; the log has
            ``wall_time_s``.
        duration_s: the simulated time (s), for the progress line.
        printer: ``print``-like.

    Returns:
        (logs, metrics), each keyed by controller name.
    """
    logs, metrics = {}, {}
    for name in controllers:
        logs[name], metrics[name] = run_one(name)
        printer(f"{name}: simulated {duration_s:.3f} s in {logs[name].wall_time_s:.2f} s")
    return logs, metrics


def job_summary(scenario_dict: dict, metrics: dict, claims: tuple, **fields) -> dict:
    """The ``summary.json`` of a job: scenario, the job's own fields, metrics, claims.

    Args:
        scenario_dict: every scenario value (``scenario_to_dict``).
        metrics: per controller.
        claims: (claims dict, note or None).
        fields: further top-level entries, after the scenario (e.g.
            ``contact_model``).
    """
    from msea_drake import __version__

    summary = {"scenario": scenario_dict, **fields, "controllers": metrics}
    summary["claims"], summary["claims_note"] = claims
    summary["versions"] = {"msea_drake": __version__, "drake": drake_version()}
    return summary


def write_job_outputs(
    summary: dict, table: str, out_dir: Path, printer, *, write_figures=None, write_replay=None
) -> list[Path]:
    """summary.json, the printed report, then the optional figures and replay.

    Args:
        summary: the job's summary (``claims`` and ``claims_note`` set).
        table: its comparison table (text).
        out_dir: the output folder.
        printer: ``print``-like.
        write_figures: None, or ``write_figures()`` -> the figure paths.
        write_replay: None, or ``write_replay(path)`` -> the replay's path
            (written to out_dir/replay.html).

    Returns:
        Every path written, each also printed.
    """
    paths = [write_summary_json(Path(out_dir) / "summary.json", summary)]
    print_job_report(summary, table, printer)
    if write_figures is not None:
        paths += write_figures()
    if write_replay is not None:
        replay_path = Path(out_dir) / "replay.html"
        printer(f"recording the MSEA run into {replay_path} (opens from disk, no server)")
        paths.append(write_replay(replay_path))
    for path in paths:
        printer(f"wrote {path}")
    return paths


def drake_version() -> str:
    """The installed drake distribution's version, or "unknown"."""
    try:
        return version("drake")
    except PackageNotFoundError:
        return "unknown"
