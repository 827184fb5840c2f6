"""Tables and figures of the paper comparison (the paper's Figs. 8-12).

- :func:`comparison_table`: the fixed-width table ``msea-drake paper`` prints.
- :func:`results_table_markdown`: the README's results table, rendered from
  ``summary.json`` data; :func:`metrics_table_markdown` is the same for any
  set of runs (e.g. MSEA with k_M = k_0 in ``docs/parameters.md``).
- :func:`write_figures`: one figure per quantity (PNG and PDF) and
  ``paper_figures`` with the five panels stacked like Figs. 8-12.

The tables and figures are rendered from results only; rerunning the
scenario and rewriting the generated blocks of README.md and docs/*.md is
:mod:`msea_drake.doc_tables` (``python -m msea_drake.doc_tables
--update-readme --update-docs``).

Sign convention: the plant reports the interaction force on the robot along
+x, which is <= 0 (the obstacle on the right pushes back). Eq. (2) defines
F_I = k_m (x_R - x_O) >= 0, the magnitude; the figures plot that (as the
axis label says).
"""

import dataclasses
import math
import sys
from pathlib import Path

# Figures are matplotlib Figure objects, not pyplot: no backend is selected
# or changed, so the module works headless and inside a notebook alike.
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from msea_drake.controllers.registry import IC, MSEA, SEA, colors, linestyles

# Okabe-Ito colour-blind-safe palette: the three controllers are blue,
# orange and bluish green, the SSM baseline sky blue and dashed; limits are
# near-black dashed lines labelled at the right edge, the tank is reddish
# purple, so no limit shares a controller's colour.
# The colours and line styles are the controller table's
# (``msea_drake.controllers.registry``, ``PlotStyle.color`` / ``linestyle``).
CONTROLLER_COLORS = colors()
CONTROLLER_STYLES = linestyles()
LIMIT_COLOR = "#1a1a1a"
TANK_COLOR = "#CC79A7"
REFERENCE_COLOR = "#000000"
OBSTACLE_COLOR = "#7f7f7f"
CONTACT_LINE_COLOR = "#A50021"
STAGE_SHADES = {"II": ("#F0E442", 0.45), "III": ("#D55E00", 0.14)}
FIGURE_FORMATS = ("png", "pdf")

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


@dataclasses.dataclass(frozen=True)
class UnstatedParameter:
    """A parameter the paper does not give: where it lives and why its value.

    Attributes:
        symbol: the paper's (or our) symbol, Markdown.
        key: the dotted scenario path (``Scenario.with_values`` key).
        unit: the unit, or "" for dimensionless values and choices.
        reason: why this value.
    """

    symbol: str
    key: str
    unit: str
    reason: str


#: Section V values the paper states: (symbol, scenario key, unit, the paper's value).
PAPER_PARAMETERS = (
    ("m_R", "robot.mass_kg", "kg", 1.0),
    ("x_R(0)", "robot_initial_position_m", "m", 0.0),
    ("k_m", "contact.stiffness_N_per_m", "N/m", 100.0),
    ("x_V(t) = 2 sin t: amplitude", "reference.amplitude_m", "m", 2.0),
    ("x_V(t): angular frequency", "reference.angular_frequency_rad_per_s", "rad/s", 1.0),
    ("x_O(t) = 2.5 - sin t: offset", "obstacle.path.offset_m", "m", 2.5),
    ("x_O(t): amplitude", "obstacle.path.amplitude_m", "m", -1.0),
    ("x_O(t): angular frequency", "obstacle.path.angular_frequency_rad_per_s", "rad/s", 1.0),
    ("k_0 (IC)", "ic.stiffness_N_per_m", "N/m", 100.0),
    ("b_0 (IC)", "ic.damping_N_s_per_m", "N s/m", 20.0),
    ("E_max", "msea.max_energy_J", "J", 10.0),
    ("E_SAFE", "msea.safe_energy_J", "J", 1.0),
    ("P_SAFE", "msea.safe_power_W", "W", 0.5),
    ("s(0)", "msea.initial_tank_state", "", 5.0),
    ("SEA energy limit", "sea.energy_limit_J", "J", 3.0),
    ("SEA power limit", "sea.power_limit_W", "W", 5.0),
)

UNSTATED_PARAMETERS = (
    UnstatedParameter(
        "run length",
        "duration_s",
        "s",
        "4 pi: two periods of the reference, so two contacts.",
    ),
    UnstatedParameter(
        "T_R",
        "robot.control_period_s",
        "s",
        "1 kHz, the usual rate of torque-controlled arms; d_R is rounded up to whole "
        "periods of it (eq. 9).",
    ),
    UnstatedParameter(
        "plant step",
        "contact.plant_time_step_s",
        "s",
        "must equal T_R: the controller's zero-order hold is evaluated once per plant step.",
    ),
    UnstatedParameter(
        "F_m",
        "robot.max_force_N",
        "N",
        "a_m = F_m / m_R (eq. 8); 100 m/s^2 lets the braking distance d_R stay small next "
        "to d_P at the reference's 2 m/s. It is the slider actuator's declared limit: the "
        "URDF's effort limit, which the plant clamps to, and the controller's own clamp "
        "(`TankImpedanceController(max_force_N=...)`): its force stays within +-F_m whatever "
        'F_m,u reaches it (docs/reliability.md, "The safe side under garbage").',
    ),
    UnstatedParameter(
        "j_m",
        "robot.max_jerk_m_per_s3",
        "m/s^3",
        "jerk limit of the rapid stop (Fig. 4) and of the Stage II profile (eq. 16); "
        "a_m is reached in 0.1 s.",
    ),
    UnstatedParameter(
        "T_s",
        "estimator.sample_period_s",
        "s",
        "50 Hz, a common depth-camera or lidar rate; eq. (10)'s K_t grows with it.",
    ),
    UnstatedParameter(
        "sigma",
        "sensor.noise_sigma_m",
        "m",
        "Gaussian range noise of a good time-of-flight sensor at ~1 m.",
    ),
    UnstatedParameter(
        "closest-pair search",
        "sensor.closest_pair_search",
        "",
        "with several robot geometries (the arm): search every pair each T_s and follow "
        "the closest one per tick (`every_tick`: search every tick); the ranges are always "
        "exact. No effect on the slider (one pair).",
    ),
    UnstatedParameter(
        "l + 1",
        "estimator.window_size",
        "",
        "samples in eq. (11)'s window (l = 4): 80 ms of history, short enough to follow a "
        "2 m/s closing speed.",
    ),
    UnstatedParameter(
        "sigma floor",
        "estimator.noise_sigma_floor_m",
        "m",
        "the sensor's rated noise: a 5-sample residual sigma alone underestimates it "
        "(see interpretation.md, eq. 11); 0 gives the literal estimate.",
    ),
    UnstatedParameter(
        "d_P",
        "estimator.perception_range_m",
        "m",
        "perception range: beyond it dbar = d_P (eq. 7). It must exceed d_R + d_O at the "
        "fastest approach (Remark 5).",
    ),
    UnstatedParameter(
        "eq. (11) mode",
        "estimator.mode",
        "",
        "line fit over the window (mean and closing speed); `mean` is the literal reading.",
    ),
    UnstatedParameter(
        "dbar_O",
        "obstacle.bubble.nominal_bubble_m",
        "m",
        "minimum obstacle bubble of eq. (10): 5 cm for a rigid box.",
    ),
    UnstatedParameter(
        "v_ref",
        "obstacle.bubble.speed_reference_m_per_s",
        "m/s",
        "K_v = 1 + v / v_ref: the bubble doubles at 1 m/s closing speed.",
    ),
    UnstatedParameter(
        "T_ref",
        "obstacle.bubble.sample_period_reference_s",
        "s",
        "K_t = 1 + T_s / T_ref: a 10 Hz sensor doubles the bubble.",
    ),
    UnstatedParameter(
        "K_a",
        "obstacle.bubble.frontal_impact_gain",
        "",
        "angle gain at a frontal impact; 1 because the 1-DOF scene has only frontal impacts.",
    ),
    UnstatedParameter(
        "m_O",
        "obstacle.mass_kg",
        "kg",
        "the obstacle follows its path through a stiff PD, so its mass barely matters; it "
        "does not enter eq. (10) unless `obstacle.bubble.obstacle_mass_kg` is set.",
    ),
    UnstatedParameter(
        "k_M",
        "msea.free_motion_stiffness_N_per_m",
        "N/m",
        "Stage I stiffness: the paper asks 0 < k_0 < k_M (eq. 20) but gives no value. "
        "4 k_0 doubles the free-motion bandwidth; much of MSEA's better tracking comes "
        "from it (table below).",
    ),
    UnstatedParameter(
        "k_0 (MSEA)",
        "msea.contact_stiffness_N_per_m",
        "N/m",
        "Stage III stiffness, the paper's k_0 (the same for all controllers).",
    ),
    UnstatedParameter(
        "k (SEA)",
        "sea.stiffness_N_per_m",
        "N/m",
        "SEA's nominal stiffness: the paper's k_0.",
    ),
    UnstatedParameter(
        "b_sat",
        "msea.damping_saturation_N_s_per_m",
        "N s/m",
        "Remark 7's tanh saturation of eq. (18); below m_R / T_R = 1000 N s/m, above "
        "which a damping held for one period would overshoot.",
    ),
    UnstatedParameter(
        "eps",
        "msea.min_tank_energy_J",
        "J",
        "tank floor of eq. (23), small next to H(0) = 12.5 J.",
    ),
    UnstatedParameter(
        "H_max",
        "msea.max_tank_energy_J",
        "J",
        "tank capacity (finite, >= H(0)); none means H(0) = 12.5 J, so the tank never stores "
        "more than it started with. The level stays within [0, H_max] for any input.",
    ),
    UnstatedParameter(
        "d_delta",
        "msea.switching.distance_margin_m",
        "m",
        "Remark 8 distance dead-zone: II -> I only once d >= d_delta.",
    ),
    UnstatedParameter(
        "F_delta",
        "msea.switching.force_margin_N",
        "N",
        "Remark 8 force dead-zone: III when |F_I| >= F_delta, released below F_delta / 2.",
    ),
    UnstatedParameter(
        "dwell",
        "msea.switching.min_dwell_s",
        "s",
        "no switch towards a less conservative stage within this time of the last one.",
    ),
    UnstatedParameter(
        "repeat hold",
        "msea.switching.repeat_hold_s",
        "s",
        "a second or later II -> I return within one approach waits this long in Stage II "
        "(one I -> II -> I cycle per hold: a flickering sensor cannot chatter, a hovering "
        "hand does not hold the robot in Stage II).",
    ),
    UnstatedParameter(
        "min braking time",
        "msea.min_braking_time_s",
        "s",
        "the eq. (17) stiffness ramp lasts at least this long, so k never jumps.",
    ),
    UnstatedParameter(
        "stiffness blend",
        "msea.stiffness_blend_time_s",
        "s",
        "after a switch the stiffness rises to the new nominal value linearly over this "
        "time (no force step, Remark 8's smooth transition).",
    ),
    UnstatedParameter(
        "eq. (15) plan",
        "msea.braking_plan_mode",
        "",
        "`exact` work and distance balance; `literal` is eq. (15).",
    ),
    UnstatedParameter(
        "eq. (17) target",
        "msea.stiffness_ramp_target",
        "",
        "`handover` (the default): ramp to the stiffness Stage III will apply; "
        "`handover_closing`: the same while closing in, k_0 while moving away (an obstacle "
        "that retreats after contact, as here); `contact_stiffness` is literal eq. (17) "
        "(ramp to k_0).",
    ),
    UnstatedParameter(
        "Stage I proximity range",
        "msea.proximity_energy_range_m",
        "m",
        "0: eq. (12) as printed. > 0: Remark 5's exteroception-adjusted E_max, falling "
        "linearly to E_SAFE as dbar closes within this range while the spring pulls toward "
        "the obstacle (the arm scenarios use 0.25-0.3 m; docs/interpretation.md).",
    ),
    UnstatedParameter(
        "Stage III push response",
        "msea.push_response",
        "",
        "`paper`: eqs. (19)-(21) as printed; `yield`: the robot yields to an obstacle that "
        "pushes (ratchet, bounded push, routing; docs/interpretation.md).",
    ),
    UnstatedParameter(
        "push memory",
        "msea.push_memory_s",
        "s",
        "with `yield`, a Stage III stay that begins this soon after the last keeps its "
        "yield offset (the contact force flickers during a push).",
    ),
    UnstatedParameter(
        "T_r (SSM)",
        "ssm.reaction_time_s",
        "s",
        "reaction time of the SSM baseline's S_p (ISO/TS 15066 eq. 1): the 20 ms sensor "
        "period plus the estimator window, controller and stop latency.",
    ),
    UnstatedParameter(
        "a (SSM)",
        "ssm.deceleration_m_per_s2",
        "m/s^2",
        "the braking deceleration S_p assumes and the protective stop applies: a tenth of "
        "a_m, a conservative guarantee.",
    ),
    UnstatedParameter(
        "C (SSM)",
        "ssm.intrusion_distance_m",
        "m",
        "intrusion distance of S_p: 0, the range is measured to the obstacle's surface.",
    ),
    UnstatedParameter(
        "Z_d (SSM)",
        "ssm.sensor_uncertainty_m",
        "m",
        "sensor position uncertainty of S_p: 3 sigma of the 5 mm range noise.",
    ),
    UnstatedParameter(
        "Z_r (SSM)",
        "ssm.robot_uncertainty_m",
        "m",
        "robot position uncertainty of S_p: 0, the slider's position is exact.",
    ),
    UnstatedParameter(
        "v_max (SSM)",
        "ssm.max_speed_m_per_s",
        "m/s",
        "speed limit of the governed reference x_G: above the reference's 2 m/s, so only "
        "S_p limits it.",
    ),
    UnstatedParameter(
        "T (SSM)",
        "ssm.control_period_s",
        "s",
        "the governor's tick: must equal T_R.",
    ),
    UnstatedParameter(
        "k_0 (SSM)",
        "ssm.stiffness_N_per_m",
        "N/m",
        "nominal impedance under the governor: IC's k_0, so SSM is IC away from the obstacle.",
    ),
    UnstatedParameter(
        "b_0 (SSM)",
        "ssm.damping_N_s_per_m",
        "N s/m",
        "IC's b_0.",
    ),
    UnstatedParameter(
        "contact dissipation",
        "contact.dissipation_s_per_m",
        "s/m",
        "Hunt-Crossley dissipation, just enough for Drake's contact solver.",
    ),
)


def scenario_value(scenario, key: str):
    """The value at a dotted scenario path, e.g. ``"msea.max_energy_J"``."""
    value = scenario
    for name in key.split("."):
        value = getattr(value, name)
    return value


def _value_text(value) -> str:
    if value is None:
        return "none"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def parameters_table_markdown(scenario) -> str:
    """The table of unstated parameters with their values in ``scenario``."""
    lines = ["| symbol | scenario key | value | why |", "|---|---|---|---|"]
    for item in UNSTATED_PARAMETERS:
        value = _value_text(scenario_value(scenario, item.key))
        unit = f" {item.unit}" if item.unit and value != "none" else ""
        lines.append(f"| {item.symbol} | `{item.key}` | {value}{unit} | {item.reason} |")
    return "\n".join(lines)


def paper_parameters_table_markdown(scenario) -> str:
    """The Section V values the paper states, beside the scenario's values."""
    lines = ["| symbol | scenario key | paper | scenario |", "|---|---|---|---|"]
    for symbol, key, unit, paper_value in PAPER_PARAMETERS:
        unit_text = f" {unit}" if unit else ""
        value = _value_text(scenario_value(scenario, key))
        lines.append(f"| {symbol} | `{key}` | {paper_value:g}{unit_text} | {value}{unit_text} |")
    return "\n".join(lines)


def iso_regions_table_markdown() -> str:
    """The ISO/TS 15066 body-region table (``msea_drake.core.iso15066``), one row per region."""
    from msea_drake.core.iso15066 import BODY_REGION_TABLE, BODY_REGIONS

    lines = [
        "| body region | ISO/TS 15066 region | k [N/mm] | m_H [kg] | F quasi-static [N] "
        "| F_T transient [N] | E limit [J] | F_T^2 / (2k) [J] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in BODY_REGION_TABLE:
        region = BODY_REGIONS.get(row.name)
        if region is None:
            limits = "- | - | - | -"
        else:
            derived = "" if row.energy_limit_J is not None else " (derived)"
            limits = (
                f"{region.quasi_static_force_N:g} | {region.transient_force_N:g} | "
                f"{region.energy_limit_J:.2f}{derived} | {region.safe_energy_J:.2f}"
            )
        lines.append(
            f"| `{row.name}` | {row.iso_name.replace('_', ' / ')} | {row.stiffness_N_per_mm:g} | "
            f"{row.effective_mass_kg:g} | {limits} |"
        )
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


# ---------------------------------------------------------------- figures


def _shade_stages(axis, msea_metrics: dict | None) -> None:
    """Stage II/III shading and contact start/end lines of the MSEA run."""
    if not msea_metrics:
        return
    for item in msea_metrics.get("stage_intervals") or []:
        if item["stage"] in STAGE_SHADES:
            color, alpha = STAGE_SHADES[item["stage"]]
            axis.axvspan(item["start_s"], item["end_s"], color=color, alpha=alpha, lw=0, zorder=0)
    for start, end in msea_metrics.get("contact_intervals_s") or []:
        for time in (start, end):
            axis.axvline(time, color=CONTACT_LINE_COLOR, lw=0.8, ls="--", zorder=1)


def _shading_handles(msea_metrics: dict | None) -> list:
    if not msea_metrics:
        return []
    return [
        Patch(color=STAGE_SHADES["II"][0], alpha=STAGE_SHADES["II"][1], label="MSEA Stage II"),
        Patch(color=STAGE_SHADES["III"][0], alpha=STAGE_SHADES["III"][1], label="MSEA Stage III"),
        Line2D([], [], color=CONTACT_LINE_COLOR, lw=0.8, ls="--", label="MSEA contact start/end"),
    ]


def _limit_line(axis, value: float, label: str, style, *, on_top: bool = False) -> None:
    """A horizontal limit, labelled just outside the right edge of the axes.

    Drawn behind the curves (a curve held at its limit stays visible) unless
    ``on_top``, for a dotted limit that a saturated curve would hide entirely.
    """
    axis.axhline(value, color=LIMIT_COLOR, lw=1.4, ls=style, zorder=4 if on_top else 2)
    _right_label(axis, value, label)


def _right_label(axis, value: float, label: str, color: str = LIMIT_COLOR) -> None:
    """A label just outside the right edge of the axes at height ``value``."""
    axis.annotate(
        label,
        xy=(1.0, value),
        xycoords=("axes fraction", "data"),
        xytext=(4, 0),
        textcoords="offset points",
        va="center",
        ha="left",
        fontsize=8,
        color=color,
    )


def _plot_each(axis, logs: dict, signal, label_suffix: str = "") -> None:
    """One line per controller: ``signal(log)`` against time."""
    for name, log in logs.items():
        axis.plot(
            log.time_s,
            signal(log),
            color=CONTROLLER_COLORS[name],
            ls=CONTROLLER_STYLES[name],
            lw=1.5,
            label=f"{name}{label_suffix}",
            zorder=3,
        )


def _panel_positions(axis, logs, scenario) -> None:
    any_log = next(iter(logs.values()))
    axis.plot(
        any_log.time_s,
        any_log.reference_position_m,
        color=REFERENCE_COLOR,
        ls=":",
        lw=1.3,
        label="$x_V$ reference",
        zorder=3,
    )
    axis.plot(
        any_log.time_s,
        any_log.obstacle_position_m,
        color=OBSTACLE_COLOR,
        lw=2.2,
        label="$x_O$ obstacle",
        zorder=2,
    )
    _plot_each(axis, logs, lambda log: log.robot_position_m, " $x_R$")
    axis.set_ylabel("position [m]")


def _panel_force(axis, logs, scenario) -> None:
    # Eq. (2): F_I = k_m (x_R - x_O) >= 0; the plant's signal is the force on
    # the robot along +x, i.e. -F_I.
    _plot_each(axis, logs, lambda log: -log.interaction_force_N)
    axis.set_ylabel("$F_I$ [N]\n(eq. 2, $\\geq 0$)")


def _panel_energy(axis, logs, scenario) -> None:
    _plot_each(axis, logs, lambda log: log.telemetry["total_energy_J"], " $E_{tot}$")
    if MSEA in logs:
        axis.plot(
            logs[MSEA].time_s,
            logs[MSEA].telemetry["tank_energy_J"],
            color=TANK_COLOR,
            lw=1.5,
            ls="-.",
            label="MSEA tank $H(s)$",
            zorder=3,
        )
        _limit_line(axis, scenario.msea.max_energy_J, "$E_{max}$", "--")
        _limit_line(axis, scenario.msea.safe_energy_J, "$E_{SAFE}$", "--")
    if SEA in logs:
        _limit_line(axis, scenario.sea.energy_limit_J, "SEA limit", (0, (1, 1.5)), on_top=True)
    axis.set_ylabel("energy [J]")


def _panel_stiffness(axis, logs, scenario) -> None:
    _plot_each(axis, logs, lambda log: log.telemetry["stiffness_N_per_m"])
    axis.set_ylabel("stiffness $k$ [N/m]")


def _panel_damping(axis, logs, scenario) -> None:
    _plot_each(axis, logs, lambda log: log.telemetry["damping_N_s_per_m"])
    if MSEA in logs:
        _limit_line(axis, scenario.msea.damping_saturation_N_s_per_m, "$b_{sat}$ (Rem. 7)", "--")
    axis.set_ylabel("damping $b$ [N s/m]")


def _panel_metric(axis, logs, scenario) -> None:
    log = logs[MSEA]
    for key, color, label in (
        ("safety_metric_m", "#000000", "$d$ (eq. 7)"),
        ("perceived_distance_m", "#56B4E9", "$\\bar d = \\min(d_S, d_P)$"),
        ("braking_distance_m", "#D55E00", "$d_R$ (eqs. 8-9)"),
        ("obstacle_bubble_m", "#CC79A7", "$d_O$ (eq. 10)"),
    ):
        axis.plot(log.time_s, log.metric[key], color=color, lw=1.4, label=label, zorder=3)
    axis.axhline(0.0, color="0.3", lw=0.8)
    axis.set_ylabel("distance [m]")


#: (file stem, title, panel function) of the single figures.
FIGURES = (
    ("positions", "Fig. 8: reference, robot and obstacle positions", _panel_positions),
    ("interaction_force", "Fig. 9: interaction force $F_I$", _panel_force),
    ("energy", "Fig. 10: total energy $E_{tot}$ (eq. 5) and MSEA tank energy", _panel_energy),
    ("stiffness", "Fig. 11: stiffness $k$", _panel_stiffness),
    ("damping", "Fig. 12: damping $b$", _panel_damping),
)
METRIC_FIGURE = ("safety_metric", "MSEA safety metric $d$ (eq. 7) and its parts", _panel_metric)


def _save(figure, out_dir: Path, stem: str, formats) -> list:
    paths = []
    for extension in formats:
        path = out_dir / f"{stem}.{extension}"
        figure.savefig(path, bbox_inches="tight", dpi=150 if extension == "png" else None)
        paths.append(path)
    return paths


def _single_figure(logs, msea, scenario, title, panel):
    figure = Figure(figsize=(9.5, 4.0))
    axis = figure.subplots()
    _shade_stages(axis, msea)
    panel(axis, logs, scenario)
    axis.set_title(title)
    axis.set_xlabel("time $t$ [s]")
    axis.grid(True, alpha=0.3)
    axis.set_xlim(0.0, max(log.time_s[-1] for log in logs.values()))
    handles, _ = axis.get_legend_handles_labels()
    # Outside the axes on the right (past the limit labels, if any): never on data.
    axis.legend(
        handles=handles + _shading_handles(msea),
        loc="upper left",
        bbox_to_anchor=(1.12 if axis.texts else 1.01, 1.0),
        fontsize=8,
        frameon=False,
    )
    return figure


def _multi_panel_figure(logs, msea, scenario):
    figure = Figure(figsize=(9.0, 12.5), layout="constrained")
    axes = figure.subplots(len(FIGURES), 1, sharex=True)
    for axis, (stem, title, panel) in zip(axes, FIGURES, strict=True):
        _shade_stages(axis, msea)
        panel(axis, logs, scenario)
        axis.set_title(title, fontsize=10, loc="left")
        axis.grid(True, alpha=0.3)
        # The controllers and the shading are in the figure legend; a panel's
        # other curves (x_V, x_O, the tank) get a legend outside on the right.
        # The tank is labelled at its right end, like the limits.
        own = [line for line in axis.get_lines() if not line.get_label().startswith(("_", *logs))]
        if own:
            axis.legend(
                handles=own, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False
            )
        if stem == "energy" and MSEA in logs:
            tank_J = logs[MSEA].telemetry["tank_energy_J"]
            _right_label(axis, float(tank_J[-1]), "MSEA tank $H(s)$", TANK_COLOR)
    axes[-1].set_xlabel("time $t$ [s]")
    axes[-1].set_xlim(0.0, max(log.time_s[-1] for log in logs.values()))
    controller_handles = [
        Line2D([], [], color=CONTROLLER_COLORS[name], lw=1.8, label=name) for name in logs
    ]
    figure.legend(
        handles=controller_handles + _shading_handles(msea),
        loc="outside upper center",
        ncol=len(controller_handles) + 3,
        fontsize=9,
        frameon=False,
    )
    return figure


def write_figures(logs: dict, summary: dict, out_dir, scenario, formats=FIGURE_FORMATS) -> list:
    """Writes the figures of Figs. 8-12, the MSEA safety metric and a 5-panel figure.

    Every figure is written in each of ``formats`` (PNG for viewing, PDF as
    vector graphics for papers): ``positions``, ``interaction_force``,
    ``energy``, ``stiffness``, ``damping``, ``safety_metric`` (MSEA only) and
    ``paper_figures`` (the five panels of Figs. 8-12 stacked, shared time axis).

    Args:
        logs: RunLog by controller name.
        summary: the summary dict (for stage intervals and contacts).
        out_dir: a pathlib.Path folder.
        scenario: the Scenario (for the limit lines).
        formats: file extensions understood by matplotlib.

    Returns:
        The written paths.
    """
    out_dir = Path(out_dir)
    msea = summary["controllers"].get(MSEA)
    paths = []
    figures = list(FIGURES) + ([METRIC_FIGURE] if MSEA in logs else [])
    for stem, title, panel in figures:
        paths += _save(_single_figure(logs, msea, scenario, title, panel), out_dir, stem, formats)
    paths += _save(_multi_panel_figure(logs, msea, scenario), out_dir, "paper_figures", formats)
    return paths


if __name__ == "__main__":
    # The command line moved to msea_drake.doc_tables. It runs the paper job,
    # which imports this module, so forwarding to it from here would be an
    # import circle: the old command names the new one instead.
    sys.exit(
        "msea_drake.report renders tables and figures and has no command line; the docs' "
        "tables are regenerated by `python -m msea_drake.doc_tables --update-readme "
        "--update-docs` (or `--check`)"
    )
