"""The paper comparison's results tables: the printed table and the Markdown ones.

:func:`comparison_table` is the fixed-width table ``msea-drake paper``
prints; :func:`results_table_markdown` the README's results table and
:func:`metrics_table_markdown` the same for any set of runs;
:func:`options_table_markdown` the MSEA runs under each of the paper's
literal readings (``INTERPRETATION_OPTIONS``) and
:func:`stiffness_table_markdown` MSEA with k_M = k_0 beside IC, SEA and MSEA.
Moved from ``msea_drake.report``, which re-exports them.
"""

import math

from msea_drake.controllers.registry import IC, MSEA, SEA

TABLE_COLUMNS = (
    ("peak_interaction_force_N", "peak |F_I| [N]", "{:.2f}"),
    ("contact_impulse_Ns", "impulse [N s]", "{:.2f}"),
    ("tracking_rmse_m", "RMSE [m]", "{:.3f}"),
    ("tracking_rmse_free_m", "RMSE free [m]", "{:.3f}"),
    ("max_energy_in_contact_J", "max E contact [J]", "{:.2f}"),
    ("max_energy_stage3_J", "max E III [J]", "{:.2f}"),
    ("min_tank_energy_J", "min tank [J]", "{:.2f}"),
    ("stage_switches", "switches", "{:d}"),
    ("wall_time_s", "wall [s]", "{:.2f}"),
)


def comparison_table(summary: dict) -> str:
    """A fixed-width text table of the main metrics, one column per controller.

    Args:
        summary: the ``summary.json`` dict.

    Returns:
        The table, one line per metric.
    """
    names = list(summary["controllers"])
    header = ["metric".ljust(20)] + [name.rjust(10) for name in names]
    lines = [" ".join(header)]
    for key, label, fmt in TABLE_COLUMNS:
        cells = [label.ljust(20)]
        for name in names:
            value = summary["controllers"][name].get(key)
            cells.append(("-" if value is None else fmt.format(value)).rjust(10))
        lines.append(" ".join(cells))
    return "\n".join(lines)


# ---------------------------------------------------------------- Markdown


def _stage_time(name: str):
    def get(metrics):
        stage_time = metrics.get("stage_time_s")
        return None if stage_time is None else stage_time[name]

    return get


def _field(key: str):
    return lambda metrics: metrics.get(key)


def stage_sequence_text(metrics: dict) -> str:
    """The stage switches and their pattern, e.g. ``8 (I→II→III→II→I per contact)``.

    Args:
        metrics: one controller's entry of ``summary.json``.

    Returns:
        The count, followed by the excursion pattern from Stage I when the
        controller has stages; "-" without stages.
    """
    intervals = metrics.get("stage_intervals")
    if not intervals:
        return "-"
    names = [item["stage"] for item in intervals]
    excursions = []
    current = []
    for name in names[1:] if names[0] == "I" else names:
        if name == "I":
            excursions.append(current)
            current = []
        else:
            current.append(name)
    patterns = {"→".join(["I", *excursion, "I"]) for excursion in excursions if excursion}
    count = metrics["stage_switches"]
    if len(patterns) == 1 and not current:
        return f"{count} ({patterns.pop()} per contact)"
    return f"{count} ({'→'.join(names)})"


#: Rows of the Markdown results tables: (label, getter, format).
MARKDOWN_ROWS = (
    ("peak \\|F_I\\| [N]", _field("peak_interaction_force_N"), "{:.2f}"),
    ("contact impulse ∫\\|F_I\\| dt [N s]", _field("contact_impulse_Ns"), "{:.2f}"),
    ("tracking RMSE, whole run [m]", _field("tracking_rmse_m"), "{:.3f}"),
    ("tracking RMSE outside contact [m]", _field("tracking_rmse_free_m"), "{:.3f}"),
    ("max E_tot in contact [J]", _field("max_energy_in_contact_J"), "{:.2f}"),
    ("max E_tot in Stage III [J]", _field("max_energy_stage3_J"), "{:.2f}"),
    ("min tank energy H [J]", _field("min_tank_energy_J"), "{:.2f}"),
    ("time in Stage II [s]", _stage_time("II"), "{:.3f}"),
    ("peak \\|F_C\\| [N]", _field("peak_control_force_N"), "{:.2f}"),
)


def _cell(value, fmt: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return fmt.format(value)


def metrics_table_markdown(columns: list[tuple[str, dict]]) -> str:
    """A Markdown table of the run metrics, one column per run.

    Args:
        columns: (header, metrics) pairs; metrics as in ``summary.json``.

    Returns:
        The table (no trailing newline).
    """
    lines = [
        "| metric | " + " | ".join(header for header, _ in columns) + " |",
        "|---|" + "---|" * len(columns),
    ]
    for label, getter, fmt in MARKDOWN_ROWS:
        cells = [_cell(getter(metrics), fmt) for _, metrics in columns]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    switches = [
        stage_sequence_text(metrics) if metrics.get("stage_intervals") else "-"
        for _, metrics in columns
    ]
    lines.append("| stage switches | " + " | ".join(switches) + " |")
    return "\n".join(lines)


def results_table_markdown(summary: dict) -> str:
    """The README's results table from a ``summary.json`` dict (one column per controller)."""
    return metrics_table_markdown(list(summary["controllers"].items()))


#: The paper's literal readings, each selectable by scenario values (see
#: docs/interpretation.md). examples/interpretation_options.py runs the same
#: list (tests/test_docs.py checks they agree).
INTERPRETATION_OPTIONS = (
    ("default reading", {}),
    ("eq. (11) raw window mean", {"estimator.mode": "mean"}),
    ("eq. (11) no sigma floor", {"estimator.noise_sigma_floor_m": 0.0}),
    ("eq. (15) literal a*", {"msea.braking_plan_mode": "literal"}),
    ("eq. (17) ramp to k_0", {"msea.stiffness_ramp_target": "contact_stiffness"}),
    ("eq. (17) hand-over target moving away too", {"msea.stiffness_ramp_target": "handover"}),
)

OPTION_COLUMNS = (
    ("peak \\|F_I\\| [N]", _field("peak_interaction_force_N"), "{:.2f}"),
    ("RMSE free [m]", _field("tracking_rmse_free_m"), "{:.3f}"),
    ("max E_tot III [J]", _field("max_energy_stage3_J"), "{:.3f}"),
    ("min tank [J]", _field("min_tank_energy_J"), "{:.2f}"),
    ("Stage II [s]", _stage_time("II"), "{:.3f}"),
    ("switches", _field("stage_switches"), "{:d}"),
)


def options_table_markdown(rows: list[tuple[str, dict, dict]]) -> str:
    """A Markdown table of MSEA runs under each reading, one row per option.

    Args:
        rows: (label, scenario changes, metrics) triples.

    Returns:
        The table (no trailing newline).
    """
    lines = [
        "| reading | scenario values | " + " | ".join(c[0] for c in OPTION_COLUMNS) + " |",
        "|---|---|" + "---|" * len(OPTION_COLUMNS),
    ]
    for label, changes, metrics in rows:
        values = ", ".join(f"`{key}: {value}`" for key, value in changes.items()) or "(none)"
        cells = [_cell(getter(metrics), fmt) for _, getter, fmt in OPTION_COLUMNS]
        lines.append(f"| {label} | {values} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def stiffness_table_markdown(summary: dict, same_stiffness_metrics: dict, scenario) -> str:
    """IC, SEA, MSEA and MSEA with k_M = k_0 side by side."""
    controllers = summary["controllers"]
    k_M = scenario.msea.free_motion_stiffness_N_per_m
    k_0 = scenario.msea.contact_stiffness_N_per_m
    return metrics_table_markdown(
        [
            (IC, controllers[IC]),
            (SEA, controllers[SEA]),
            (f"{MSEA}, k_M = {k_M:g} N/m", controllers[MSEA]),
            (f"{MSEA}, k_M = k_0 = {k_0:g} N/m", same_stiffness_metrics),
        ]
    )
