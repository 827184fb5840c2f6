"""The paper comparison's figures (the paper's Figs. 8-12): colours, panels and files.

:func:`write_figures` writes one figure per quantity (PNG and PDF) and
``paper_figures`` with the five panels stacked like Figs. 8-12; the panels
are ``FIGURES`` and ``METRIC_FIGURE``. Figures are matplotlib ``Figure``
objects, not pyplot. Moved from ``msea_drake.report``, which re-exports
them.
"""

from pathlib import Path

# Figures are matplotlib Figure objects, not pyplot: no backend is selected
# or changed, so the module works headless and inside a notebook alike.
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from msea_drake.controllers.registry import MSEA, SEA, colors, linestyles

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
