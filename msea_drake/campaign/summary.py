"""Campaign outputs: results.parquet, summary.json, pareto.png, violations.csv.

``results.parquet`` has one row per (sample, controller) with the columns

- ``sample``, ``controller``, ``seed`` (the scenario's noise seed),
  ``refused_draws``, ``error`` (None or the traceback), ``error_message``
  (its one line that names what failed) and ``reproduce`` (the command that
  re-runs a failed run; None for the others);
- the applied parameters under their dotted scenario keys
  (``obstacle.path.amplitude_m``, ..., including the values a body region
  implies);
- every scalar metric of the paper job's summary.json, flattened by
  :func:`msea_drake.campaign.engine.flatten_metrics` (``stage_time_s_I``,
  ``contact_intervals_s_count``, ...);
- ``iso_transient_force_limit_N`` (the body region's F_T, or None),
  ``iso_within_limit`` (peak force <= F_T, None without contact or region;
  the arm judges each contact itself, a clamped part against its
  quasi-static limit: ``iso_force_limit_N``, ``iso_limit_kind``);
- ``violation_count`` and ``violations`` (a JSON list of {name, time_s,
  value, limit, message}).

``summary.json`` holds per controller the counts, the median and 5/25/75/95th
percentiles of every numeric metric, the invariant violations by name and the
fraction of runs with contact whose contacts kept within the ISO/TS 15066
force limit that applies (the body region's transient limit; on the arm the
quasi-static one for a clamped part); and, over samples where every controller needed ran, the
fraction where MSEA Pareto-dominates IC, SEA and both on (peak interaction
force, free-motion RMSE): no worse on both and better on one.
``violations.csv`` lists every invariant violation, ISO/TS 15066 exceedance
and failed run with a command that reproduces it from the sample's scenario
file, written to ``scenarios/sample_NNNNN.yaml``.

A spread with cases adds the column ``case`` and ``summary.json["cases"]``:
per case and controller (:func:`case_summary`) the runs with contact, the
peak force's median, p95 and max over the runs, the contacts within the
limit that applies to each (quasi-static or transient), the
robot-attributable Stage III energy over E_SAFE, and the free-motion RMSE
over IC's on the same sample.
"""

import json
import math
from pathlib import Path

import numpy as np

from msea_drake.campaign.engine import error_message
from msea_drake.campaign.store import write_atomically
from msea_drake.controllers.registry import IC, MSEA, PFL, SEA, tab_colors
from msea_drake.core.iso15066 import BODY_REGIONS
from msea_drake.run_records import job_reproduce_command
from msea_drake.summary_json import write_summary_json

#: Metrics of the Pareto plot and the dominance fractions.
PEAK_FORCE = "peak_interaction_force_N"
FREE_RMSE = "tracking_rmse_free_m"
#: Percentiles reported per metric.
PERCENTILES = (5, 25, 50, 75, 95)
#: Columns that are not metrics.
BOOKKEEPING = (
    "sample",
    "controller",
    "seed",
    "refused_draws",
    "error",
    "error_message",
    "reproduce",
)
#: Text columns (``string`` dtype even when every row has None).
TEXT_COLUMNS = ("controller", "error", "error_message", "reproduce", "case")
#: The per-case summary's columns: contacts per run, those within the
#: applicable limit, and the robot's Stage III energy over E_SAFE.
CONTACTS = "contacts_count"
CONTACTS_WITHIN = "contacts_within_applicable_limit"
ROBOT_ENERGY_OVER_SAFE = "robot_energy_stage3_over_safe"
#: The robot-attributable Stage III energy's bound (issue 19's push claim).
ROBOT_ENERGY_BOUND = 1.05


def result_rows(samples, records) -> list[dict]:
    """Joins each record with its sample's parameters and ISO/TS 15066 verdict."""
    by_index = {sample.index: sample for sample in samples}
    rows = []
    for record in records:
        sample = by_index[record["sample"]]
        violations = record.get("violations") or []
        row = {
            "sample": record["sample"],
            "controller": record["controller"],
            "seed": sample.seed,
            "refused_draws": sample.refused_draws,
            "error": record.get("error"),
            "error_message": error_message(record.get("error")),
            "reproduce": None,
        }
        if getattr(sample, "case", None) is not None:
            row["case"] = sample.case
        row.update({key: sample.values[key] for key in sorted(sample.values)})
        row.update(
            {
                key: value
                for key, value in record.items()
                if key not in ("sample", "controller", "error", "violations")
            }
        )
        if "iso_within_limit" not in record:
            # A scene whose runs do not judge their contacts themselves (the
            # slider): the drawn body region's limit against the peak. The
            # arm judges each contact against the region it hit.
            region = sample.values.get("obstacle.body_region")
            limit = BODY_REGIONS[region].transient_force_N if region is not None else None
            peak = record.get(PEAK_FORCE)
            in_contact = bool(record.get("contact_intervals_s_count"))
            row["iso_body_region"] = region
            row["iso_transient_force_limit_N"] = limit
            row["iso_within_limit"] = (
                bool(peak <= limit)
                if limit is not None and peak is not None and in_contact
                else None
            )
        row["violation_count"] = len(violations)
        row["violations"] = json.dumps(violations)
        rows.append(row)
    return rows


def results_frame(rows: list[dict]):
    """The results table as a pandas DataFrame with stable dtypes.

    Whatever is missing in some rows (a failed run, IC without stages), a
    column's dtype follows its values: ``int64`` for the bookkeeping counts,
    nullable ``Int64`` / ``boolean`` / ``string`` for integer, boolean and
    text columns, ``float64`` (NaN for missing) for the other numbers.
    """
    import pandas as pd

    columns = {}
    for row in rows:
        for key in row:
            columns.setdefault(key, None)
    if not rows:
        columns = dict.fromkeys([*BOOKKEEPING, "violation_count", "violations"])
    # A composite metric that is None for some controllers (stage_time_s for
    # IC) would give both an empty "stage_time_s" and "stage_time_s_I" columns.
    names = [
        name
        for name in columns
        if name in BOOKKEEPING
        or not (
            all(row.get(name) is None for row in rows)
            and any(other.startswith(f"{name}_") for other in columns)
        )
    ]
    data = {}
    for name in names:
        values = [row.get(name) for row in rows]
        present = [value for value in values if value is not None]
        if name in ("sample", "seed", "refused_draws", "violation_count"):
            dtype = "int64"
        elif name in TEXT_COLUMNS:
            dtype = "string"
        elif present and all(isinstance(value, bool) for value in present):
            dtype = "boolean"
        elif present and all(
            isinstance(value, int) and not isinstance(value, bool) for value in present
        ):
            dtype = "Int64"
        elif all(
            isinstance(value, int | float) and not isinstance(value, bool) for value in present
        ):
            dtype = "float64"
            values = [math.nan if value is None else float(value) for value in values]
        elif all(isinstance(value, str) for value in present):
            dtype = "string"
        else:
            dtype = object
        data[name] = pd.Series(values, dtype=dtype)
    return pd.DataFrame(data)


def _stats(values: np.ndarray) -> dict:
    if values.size == 0:
        return {"count": 0}
    stats = {"count": int(values.size), "mean": float(np.mean(values))}
    stats["min"] = float(np.min(values))
    for percentile in PERCENTILES:
        name = "median" if percentile == 50 else f"p{percentile}"
        stats[name] = float(np.percentile(values, percentile))
    stats["max"] = float(np.max(values))
    return stats


def metric_columns(frame, parameter_columns) -> list[str]:
    """Numeric metric columns (not parameters, bookkeeping or ISO/violation columns)."""
    skip = set(BOOKKEEPING) | set(parameter_columns) | {"violation_count"}
    return [
        column
        for column in frame.columns
        if column not in skip and not column.startswith("iso_") and frame[column].dtype.kind in "fi"
    ]


def _dominates(a_force, a_rmse, b_force, b_rmse) -> bool:
    no_worse = a_force <= b_force and a_rmse <= b_rmse
    return bool(no_worse and (a_force < b_force or a_rmse < b_rmse))


def dominance(frame) -> dict:
    """Fractions of samples where MSEA Pareto-dominates IC, SEA and both."""
    ok = frame[frame["error"].isna()]
    table = {}
    for row in ok.to_dict("records"):
        force, rmse = row.get(PEAK_FORCE), row.get(FREE_RMSE)
        if force is None or rmse is None or math.isnan(force) or math.isnan(rmse):
            continue
        table.setdefault(row["sample"], {})[row["controller"]] = (force, rmse)
    result = {}
    comparisons = [(IC,), (SEA,), (IC, SEA)]
    # PFL (the arm's power and force limiting baseline) joins where it ran.
    if any(PFL in entry for entry in table.values()):
        comparisons.append((PFL,))
    for others in comparisons:
        label = "msea_dominates_" + "_and_".join(name.lower() for name in others)
        compared = [entry for entry in table.values() if all(n in entry for n in (MSEA, *others))]
        wins = sum(
            all(_dominates(*entry[MSEA], *entry[name]) for name in others) for entry in compared
        )
        result[label] = {
            "samples": len(compared),
            "fraction": wins / len(compared) if compared else None,
        }
    return result


def controller_summary(frame, parameter_columns) -> dict:
    """Per-controller counts, metric statistics, violations and the ISO fraction."""
    metrics = metric_columns(frame, parameter_columns)
    summary = {}
    for name in frame["controller"].dropna().unique():
        rows = frame[frame["controller"] == name]
        ok = rows[rows["error"].isna()]
        by_name = {}
        for text in rows["violations"].dropna():
            for violation in json.loads(text):
                by_name[violation["name"]] = by_name.get(violation["name"], 0) + 1
        iso = ok["iso_within_limit"].dropna() if "iso_within_limit" in ok else []
        iso_by_region = {}
        if len(iso) and "iso_body_region" in ok:
            for region, group in ok.dropna(subset=["iso_within_limit"]).groupby("iso_body_region"):
                iso_by_region[str(region)] = {
                    "contacts": len(group),
                    "fraction_within": float(group["iso_within_limit"].astype(bool).mean()),
                }
        entry = {
            "runs": len(rows),
            "ok": len(ok),
            "errors": int(len(rows) - len(ok)),
            "metrics": {
                column: _stats(ok[column].dropna().to_numpy(dtype=float)) for column in metrics
            },
            "violations": {
                "total": int(rows["violation_count"].sum()),
                "runs_with_violations": int((rows["violation_count"] > 0).sum()),
                "by_name": by_name,
            },
            "iso15066": {
                "contacts": len(iso),
                # The limit that applies to each run's contacts
                # (iso_within_limit): the transient one, or for a clamp on
                # the arm the quasi-static one.
                "within_limit": int(np.sum(np.asarray(iso, dtype=bool))),
                "fraction_within": float(np.mean(np.asarray(iso, dtype=bool)))
                if len(iso)
                else None,
                "by_region": iso_by_region,
            },
        }
        if "all_finite" in ok:
            entry["all_finite_fraction"] = (
                float(ok["all_finite"].astype(bool).mean()) if len(ok) else None
            )
        summary[str(name)] = entry
    return summary


def _figures(values) -> dict:
    """count, median, p95 and max of the finite values (count 0 and None without any)."""
    array = np.asarray([value for value in values if value is not None], dtype=float)
    array = array[np.isfinite(array)]
    if array.size == 0:
        return {"count": 0, "median": None, "p95": None, "max": None}
    return {
        "count": int(array.size),
        "median": float(np.median(array)),
        "p95": float(np.percentile(array, 95)),
        "max": float(np.max(array)),
    }


def _column(rows, name) -> list:
    """The values of ``name`` in ``rows`` (None where missing or NaN)."""
    if name not in rows:
        return [None] * len(rows)
    return [
        None if value is None or value is pd_na() or _is_nan(value) else value
        for value in rows[name].tolist()
    ]


def pd_na():
    import pandas as pd

    return pd.NA


def _is_nan(value) -> bool:
    return isinstance(value, float) and math.isnan(value)


def case_summary(frame, controllers=None) -> dict:
    """Per case and controller: contact, force, limit, energy and tracking figures.

    Args:
        frame: the results table with a ``case`` column.
        controllers: controller names in order (default: as they appear).

    Returns:
        case -> controller -> {``runs``, ``ok``, ``runs_with_contact``,
        ``peak_force_N`` (count, median, p95, max over the ok runs, 0 N for
        a run without contact), ``contacts``, ``contacts_within_limit`` (the
        limit that applies to each: quasi-static for a part on the table,
        transient otherwise), ``robot_energy_stage3_over_safe`` (figures over
        the runs that reached Stage III, and ``above_bound``: runs above
        ``ROBOT_ENERGY_BOUND``), ``free_rmse_over_ic`` (per sample, the
        controller's free-motion RMSE over IC's on the same sample; figures
        over the samples where both have one) and ``peak_force_above_ic``
        (samples whose peak is above IC's by more than 1e-9 N)}. Empty
        without a ``case`` column.
    """
    if "case" not in frame or not len(frame):
        return {}
    ok_all = frame[frame["error"].isna()]
    ic = ok_all[ok_all["controller"] == IC]
    ic_rmse = dict(zip(ic["sample"], _column(ic, FREE_RMSE), strict=True))
    ic_peak = dict(zip(ic["sample"], _column(ic, PEAK_FORCE), strict=True))
    names = list(controllers) if controllers else list(frame["controller"].dropna().unique())
    result = {}
    for case in frame["case"].dropna().unique():
        by_controller = {}
        for name in names:
            rows = frame[(frame["case"] == case) & (frame["controller"] == name)]
            if not len(rows):
                continue
            ok = rows[rows["error"].isna()]
            contacts = [int(value or 0) for value in _column(ok, CONTACTS)]
            within = [int(value or 0) for value in _column(ok, CONTACTS_WITHIN)]
            peaks = _column(ok, PEAK_FORCE)
            energy = _figures(_column(ok, ROBOT_ENERGY_OVER_SAFE))
            energy["above_bound"] = sum(
                value is not None and value > ROBOT_ENERGY_BOUND
                for value in _column(ok, ROBOT_ENERGY_OVER_SAFE)
            )
            ratios = []
            above_ic = 0
            for sample, rmse, peak in zip(ok["sample"], _column(ok, FREE_RMSE), peaks, strict=True):
                reference = ic_rmse.get(sample)
                if rmse is not None and reference is not None and reference > 0.0:
                    ratios.append(rmse / reference)
                reference_peak = ic_peak.get(sample)
                if peak is not None and reference_peak is not None:
                    above_ic += bool(peak > reference_peak + 1e-9)
            by_controller[str(name)] = {
                "runs": len(rows),
                "ok": len(ok),
                "runs_with_contact": sum(count > 0 for count in contacts),
                "peak_force_N": _figures(peaks),
                "contacts": sum(contacts),
                "contacts_within_limit": sum(within),
                "robot_energy_stage3_over_safe": energy,
                "free_rmse_over_ic": _figures(ratios),
                "peak_force_above_ic": above_ic,
            }
        result[str(case)] = by_controller
    return result


def _cell(value, spec: str) -> str:
    return "-" if value is None else f"{value:{spec}}"


def case_table_markdown(cases: dict) -> str:
    """The per-case table of ``case_summary`` as Markdown (docs/campaigns.md)."""
    lines = [
        "| case | controller | runs with contact | peak force median / p95 / max [N] "
        "| contacts within the applicable limit | robot E_III / E_SAFE median / max "
        "(runs > 1.05) | free RMSE / IC's median / p95 | samples with a peak above IC's |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for case, by_controller in cases.items():
        for name, entry in by_controller.items():
            force = entry["peak_force_N"]
            energy = entry["robot_energy_stage3_over_safe"]
            rmse = entry["free_rmse_over_ic"]
            lines.append(
                f"| {case} | {name} | {entry['runs_with_contact']} / {entry['ok']} "
                f"| {_cell(force['median'], '.1f')} / {_cell(force['p95'], '.1f')} / "
                f"{_cell(force['max'], '.1f')} "
                f"| {entry['contacts_within_limit']} / {entry['contacts']} "
                f"| {_cell(energy['median'], '.2f')} / {_cell(energy['max'], '.2f')} "
                f"({energy['above_bound']} of {energy['count']}) "
                f"| {_cell(rmse['median'], '.2f')} / {_cell(rmse['p95'], '.2f')} "
                f"| {entry['peak_force_above_ic']} |"
            )
    return "\n".join(lines) + "\n"


def write_pareto(frame, path: Path, controllers) -> Path:
    """pareto.png: peak interaction force against free-motion RMSE, per controller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = tab_colors()
    figure, axes = plt.subplots(figsize=(7.0, 5.0))
    ok = frame[frame["error"].isna()]
    for name in controllers:
        rows = ok[ok["controller"] == name]
        if PEAK_FORCE not in rows or FREE_RMSE not in rows:
            continue
        rows = rows.dropna(subset=[PEAK_FORCE, FREE_RMSE])
        color = colors.get(name)
        axes.scatter(rows[FREE_RMSE], rows[PEAK_FORCE], s=12, alpha=0.5, color=color, label=name)
        if len(rows):
            axes.scatter(
                [rows[FREE_RMSE].median()],
                [rows[PEAK_FORCE].median()],
                s=140,
                marker="X",
                color=color,
                edgecolor="black",
            )
    axes.set_xlabel("tracking RMSE outside contact [m]")
    axes.set_ylabel("peak |F_I| [N]")
    axes.set_title(f"{frame['sample'].nunique()} samples (X: medians; lower left is better)")
    axes.grid(True, alpha=0.3)
    axes.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return path


def write_scenario_yaml(scenario, path: Path) -> Path:
    """The sample's full scenario as YAML that ``load_scenario`` reads back exactly."""
    import yaml

    from msea_drake.config import scenario_to_dict

    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(scenario_to_dict(scenario), sort_keys=False))
    return path


def reproduce_command(scenario_path: Path, scenario, controller: str, out_dir: Path) -> str:
    """The ``msea-drake paper`` line that re-runs one sample's controller."""
    return job_reproduce_command("paper", scenario_path, scenario, controller, out_dir)


def violation_rows(frame, samples, out_dir: Path, command=reproduce_command) -> list[dict]:
    """One row per invariant violation, ISO exceedance and failed run (with its command).

    ``command(scenario_path, scenario, controller, out_dir)`` gives the line
    that re-runs one (the scene's ``reproduce_command``; default: the paper
    job's).
    """
    import pandas as pd

    by_index = {sample.index: sample for sample in samples}
    rows = []
    for row in frame.to_dict("records"):
        found = list(json.loads(row["violations"])) if isinstance(row["violations"], str) else []
        within = row.get("iso_within_limit")
        if within is not None and within is not pd.NA and not bool(within):
            # The arm's rows name the limit that applied (quasi-static for a
            # clamp); the slider's are judged against the transient one.
            kind = row.get("iso_limit_kind")
            if not isinstance(kind, str):
                kind = "transient"
            limit = row.get("iso_force_limit_N")
            if limit is None or pd.isna(limit):
                limit = row["iso_transient_force_limit_N"]
            found.append(
                {
                    "name": f"iso15066_{kind}_force",
                    "time_s": None,
                    "value": row[PEAK_FORCE],
                    "limit": limit,
                    "message": (
                        f"peak force above the {row.get('iso_body_region')} "
                        f"{kind.replace('_', '-')} limit"
                    ),
                }
            )
        if isinstance(row["error"], str):
            found.append(
                {
                    "name": "error",
                    "time_s": None,
                    "value": None,
                    "limit": None,
                    "message": row.get("error_message") or error_message(row["error"]),
                }
            )
        if not found:
            continue
        sample = by_index[row["sample"]]
        scenario_path = out_dir / "scenarios" / f"sample_{row['sample']:05d}.yaml"
        if not scenario_path.exists():
            write_scenario_yaml(sample.scenario, scenario_path)
        line = command(
            scenario_path,
            sample.scenario,
            row["controller"],
            out_dir / "reproduce" / f"sample_{row['sample']:05d}",
        )
        for violation in found:
            rows.append(
                {
                    "sample": row["sample"],
                    "controller": row["controller"],
                    **violation,
                    "scenario": str(scenario_path),
                    "command": line,
                }
            )
    return rows


def _failed_run_command(row: dict, by_index: dict, out_dir: Path, command) -> str:
    """The command that re-runs a failed run (its scenario file written first)."""
    sample = by_index[row["sample"]]
    scenario_path = out_dir / "scenarios" / f"sample_{row['sample']:05d}.yaml"
    if not scenario_path.exists():
        write_scenario_yaml(sample.scenario, scenario_path)
    reproduce_dir = out_dir / "reproduce" / f"sample_{row['sample']:05d}"
    return command(scenario_path, sample.scenario, row["controller"], reproduce_dir)


def _scene_command(scene_name):
    from msea_drake.scenes.registry import registered_scene

    spec = registered_scene(scene_name) if isinstance(scene_name, str) else None
    if spec is None or spec.reproduce_command is None:
        return reproduce_command
    return spec.reproduce_command


def write_outputs(out_dir: Path, samples, result, campaign: dict, controllers) -> dict:
    """Writes results.parquet, summary.json, pareto.png and violations.csv.

    Args:
        out_dir: the output folder (created).
        samples: the drawn samples (all of them, run or not).
        result: the ``engine.EngineResult``.
        campaign: the campaign's description for summary.json.
        controllers: controller names, in order.

    Returns:
        The summary written to summary.json.
    """
    import pandas as pd

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    parameter_columns = sorted({key for sample in samples for key in sample.values})
    command = _scene_command(campaign.get("scene"))
    rows = result_rows(samples, result.records)
    by_index = {sample.index: sample for sample in samples}
    for row in rows:
        if row["error"] is not None:
            row["reproduce"] = _failed_run_command(row, by_index, out_dir, command)
    frame = results_frame(rows)
    write_atomically(out_dir / "results.parquet", lambda path: frame.to_parquet(path, index=False))
    violations = pd.DataFrame(
        violation_rows(frame, samples, out_dir, command),
        columns=[
            "sample",
            "controller",
            "name",
            "time_s",
            "value",
            "limit",
            "message",
            "scenario",
            "command",
        ],
    )
    write_atomically(out_dir / "violations.csv", lambda path: violations.to_csv(path, index=False))
    write_pareto(frame, out_dir / "pareto.png", controllers)
    completed = set(result.completed)
    summary = {
        "campaign": {
            **campaign,
            "samples_completed": len(completed),
            "interrupted": result.interrupted,
            "stopped": getattr(result, "stopped", None),
            "engine": result.engine,
            "refused_draws": int(sum(sample.refused_draws for sample in samples)),
            "parameters": parameter_columns,
        },
        "controllers": controller_summary(frame, parameter_columns),
        "dominance": dominance(frame),
        **({"cases": case_summary(frame, controllers)} if "case" in frame else {}),
        "violations": len(violations),
        "error_count": int(frame["error"].notna().sum()),
        "errors": [
            {
                "sample": int(row["sample"]),
                "controller": str(row["controller"]),
                "error": str(row["error_message"]),
                "reproduce": str(row["reproduce"]),
            }
            for row in frame[frame["error"].notna()].to_dict("records")
        ],
    }
    write_atomically(out_dir / "summary.json", lambda path: write_summary_json(path, summary))
    return summary
