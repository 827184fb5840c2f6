"""The arm job's printing and figures: the comparison table and the PNG figures.

:func:`comparison_table` is the text table ``msea-drake arm`` prints,
:func:`write_figures` the figures (TCP tracking error, contact force,
energy, k and b along u, MSEA's safety metric), MSEA's stages shaded. Moved
from ``msea_drake.scenes.arm.job``, which re-exports them.
"""

from pathlib import Path

from msea_drake.controllers.registry import MSEA, SEA, linestyles, tab_colors
from msea_drake.scenes.arm.scenario import ArmScenario


def comparison_table(summary: dict) -> str:
    """A fixed-width text table of the main per-controller figures."""
    rows = (
        ("peak contact force (N)", "peak_interaction_force_N", "{:.2f}"),
        ("closing speed at contact (m/s)", "closing_speed_at_contact_m_per_s", "{:.3f}"),
        ("m_u at that contact (kg)", "effective_mass_at_contact_kg", "{:.2f}"),
        ("contacts", "contacts", None),
        ("free-motion TCP RMSE (m)", "tracking_rmse_free_m", "{:.4f}"),
        ("TCP RMSE, all ticks (m)", "tracking_rmse_m", "{:.4f}"),
        ("max energy along u, Stage III (J)", "max_energy_stage3_J", "{:.3f}"),
        ("  of it the robot's, at most (J)", "robot_energy_stage3_J", "{:.3f}"),
        ("person's injected work along u (J)", "person_injected_work_J", "{:.3f}"),
        ("rebound speed after a push (m/s)", "rebound_speed_m_per_s", "{:.3f}"),
        ("all peaks within ISO transient limit", "all_contacts_respect_transient_limit", None),
        ("all peaks within applicable ISO limit", "all_contacts_respect_applicable_limit", None),
        ("wall time (s)", "wall_time_s", "{:.2f}"),
    )
    names = list(summary["controllers"])
    if any(summary["controllers"][name].get("clamping") for name in names):
        rows += (
            ("clamp: steady force (N)", "clamping.steady_force_N", "{:.2f}"),
            ("clamp: sqrt(2 k_eff E_SAFE) (N)", "clamping.eq20_force_bound_N", "{:.2f}"),
            ("clamp: time to stop (s)", "clamping.time_to_stop_s", "{:.3f}"),
            ("clamp: peak pressure (N/cm^2)", "clamping.peak_pressure_N_per_cm2", "{:.1f}"),
        )
    lines = ["".ljust(38) + "".join(name.rjust(10) for name in names)]
    for label, key, fmt in rows:
        cells = []
        for name in names:
            value = summary["controllers"][name].get(key)
            if key.startswith("clamping."):
                clamping = summary["controllers"][name].get("clamping") or {}
                value = clamping.get(key.removeprefix("clamping."))
            if key == "contacts":
                text = str(len(value))
            elif value is None:
                text = "-"
            elif isinstance(value, bool):
                text = "yes" if value else "NO"
            else:
                text = fmt.format(value)
            cells.append(text.rjust(10))
        lines.append(label.ljust(38) + "".join(cells))
    return "\n".join(lines)


#: The controllers' colours and line styles: the controller table's
#: (``msea_drake.controllers.registry``; the baselines of ISO/TS 15066's
#: modes are dashed, SSM, and dash-dotted, PFL).
COLORS = tab_colors()
STYLES = linestyles()
STAGE_COLORS = {"I": "white", "II": "#fff2b3", "III": "#f7c6c6"}
#: Limit lines (near-black, ``msea_drake.paper_figures.LIMIT_COLOR``): one
#: style per kind.
LIMIT_STYLES = {
    "transient": ":",
    "quasi_static": "-.",
    "energy": "--",
    "sea": (0, (1, 1.5)),
    "damping": "--",
}
#: (file stem, title, y label) of each figure, in the order they are written.
PANELS = (
    ("tcp_tracking_error", "TCP tracking error", "|p_ref - p_TCP| (m)"),
    (
        "contact_force",
        "Contact force on the person and its ISO/TS 15066 limits",
        "contact force on the person (N)",
    ),
    (
        "energy_along_u",
        "Energy along u (eq. 5) and MSEA's limits $E_{max}$, $E_{SAFE}$",
        "energy along u (J)",
    ),
    ("stiffness_along_u", "Stiffness k along u", "k along u (N/m)"),
    ("damping_along_u", "Damping b along u", "b along u (N s/m)"),
)
METRIC_PANEL = (
    "safety_metric",
    "MSEA safety metric d (eq. 7) and its parts",
    "MSEA safety metric and its parts (m)",
)
_SIGNALS = {
    "tcp_tracking_error": lambda log: log.tcp_error_m,
    "contact_force": lambda log: log.contact_force_N,
    "energy_along_u": lambda log: log.telemetry["total_energy_J"],
    "stiffness_along_u": lambda log: log.telemetry["stiffness_N_per_m"],
    "damping_along_u": lambda log: log.telemetry["damping_N_s_per_m"],
}
_METRIC_LINES = (
    ("safety_metric_m", "d, eq. (7)"),
    ("perceived_distance_m", "dbar = min(d_S, d_P)"),
    ("braking_distance_m", "d_R, braking distance (eqs. 8-9)"),
    ("obstacle_bubble_m", "d_O, obstacle bubble (eq. 10)"),
)


def iso_limits(summary: dict, scenario: ArmScenario) -> list[tuple[float, str, str]]:
    """The ISO/TS 15066 force limits the contact force figure draws.

    For each body region touched in the run (every controller's contacts,
    in order of appearance): its transient limit, and its quasi-static
    limit where a contact on it is a clamp or lasted into the quasi-static
    phase (``held_peak_force_N``). Without any contact: the transient
    limit of every part of the person, the limits that would apply.

    Args:
        summary: the arm job's summary (its contacts).
        scenario: the ArmScenario (its person, when nothing was touched).

    Returns:
        (force in N, label, LIMIT_STYLES key), e.g.
        ``(280.0, "ISO/TS 15066 hand, transient 280 N", "transient")``.
    """
    limits = {}
    contacts = [
        contact
        for metrics in summary["controllers"].values()
        for contact in metrics.get("contacts") or ()
    ]
    for contact in contacts:
        region = contact["body_region"]
        limits.setdefault((region, "transient"), contact["transient_force_limit_N"])
        if contact.get("clamped") or contact.get("held_peak_force_N") is not None:
            limits.setdefault((region, "quasi_static"), contact["quasi_static_force_limit_N"])
    if not contacts:
        from msea_drake.scenes.arm.scene_config import scene_config

        for part in scene_config(scenario).scene.parts:
            region = part.body_region
            limits.setdefault((region.name, "transient"), region.transient_force_limit_N)
    words = {"transient": "transient", "quasi_static": "quasi-static"}
    return [
        (value, f"ISO/TS 15066 {region}, {words[kind]} {value:g} N", kind)
        for (region, kind), value in limits.items()
    ]


def _limit_lines(axis, limits) -> None:
    """Labelled horizontal limits: a legend entry each and its label at the line.

    Each label sits at the right end of the axes, just above its line (just
    below it for a line in the top tenth of the axes, where a label above
    would leave them), on a light box so that a curve under it stays
    readable. The lines are drawn behind the curves (a curve held at its
    limit stays visible).

    Args:
        axis: the Axes, its curves drawn.
        limits: (value, label, line style) per limit.
    """
    # Imported here, as matplotlib is: the paper's limit colour.
    from msea_drake.paper_figures import LIMIT_COLOR

    for value, label, style in limits:
        axis.axhline(value, color=LIMIT_COLOR, lw=1.1, ls=style, zorder=2, label=label)
    low, high = axis.get_ylim()
    for value, label, _ in limits:
        below = value > low + 0.9 * (high - low)
        axis.annotate(
            label,
            xy=(0.995, value),
            xycoords=("axes fraction", "data"),
            xytext=(0, -2 if below else 2),
            textcoords="offset points",
            ha="right",
            va="top" if below else "bottom",
            fontsize=7,
            color=LIMIT_COLOR,
            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.7},
            zorder=5,
        )


def _stage_handles(msea: dict | None) -> list:
    """Legend entries for MSEA's shaded stages (those that occur in the run)."""
    from matplotlib.patches import Patch

    stages = {item["stage"] for item in (msea or {}).get("stage_intervals") or ()}
    return [
        Patch(color=STAGE_COLORS[stage], label=f"MSEA Stage {stage}")
        for stage in ("II", "III")
        if stage in stages
    ]


def arm_figures(logs: dict, summary: dict, scenario: ArmScenario) -> dict:
    """The arm figures as matplotlib Figures (module doc), by file stem.

    Each has a title (the scenario's name after it), a legend entry for
    every line (the controllers, the limits, MSEA's shaded stages) outside
    the axes on the right, and each limit labelled at its line: the
    ISO/TS 15066 force limits of the touched body regions
    (:func:`iso_limits`) on the contact force, MSEA's E_max and E_SAFE (and
    SEA's energy limit, when SEA ran) on the energy, MSEA's b_sat on the
    damping.

    Args:
        logs: ArmRunLog by controller name.
        summary: the arm job's summary (stage intervals, contacts).
        scenario: the ArmScenario (the limits' values, its name).

    Returns:
        file stem -> Figure, in the order :func:`write_figures` writes them.
    """
    from matplotlib.figure import Figure

    msea = summary["controllers"].get(MSEA)

    def shade(axis):
        for interval in (msea or {}).get("stage_intervals") or ():
            if interval["stage"] != "I":
                axis.axvspan(
                    interval["start_s"],
                    interval["end_s"],
                    color=STAGE_COLORS[interval["stage"]],
                    lw=0,
                    zorder=0,
                )

    def finish(figure, axis, title, ylabel):
        axis.set_title(f"{title} ({scenario.name})", fontsize=10)
        axis.set_ylabel(ylabel)
        axis.set_xlabel("time (s)")
        shade(axis)
        handles, _ = axis.get_legend_handles_labels()
        # Outside the axes: never on the data.
        axis.legend(
            handles=handles + _stage_handles(msea),
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            fontsize="small",
            frameon=False,
        )
        return figure

    figures = {}
    for stem, title, ylabel in PANELS:
        figure = Figure(figsize=(8, 3.2), layout="constrained")
        axis = figure.add_subplot()
        for name, log in logs.items():
            axis.plot(
                log.time_s,
                _SIGNALS[stem](log),
                color=COLORS.get(name),
                ls=STYLES.get(name, "-"),
                lw=1.0,
                label=name,
                zorder=3,
            )
        limits = []
        if stem == "contact_force":
            limits += [
                (value, label, LIMIT_STYLES[kind])
                for value, label, kind in iso_limits(summary, scenario)
            ]
        if stem == "energy_along_u" and MSEA in logs:
            for value, name in (
                (scenario.msea.max_energy_J, "$E_{max}$"),
                (scenario.msea.safe_energy_J, "$E_{SAFE}$"),
            ):
                limits.append((value, f"MSEA {name} = {value:g} J", LIMIT_STYLES["energy"]))
        if stem == "energy_along_u" and SEA in logs:
            value = scenario.sea.energy_limit_J
            limits.append((value, f"SEA energy limit {value:g} J", LIMIT_STYLES["sea"]))
        if stem == "damping_along_u" and MSEA in logs:
            value = scenario.msea.damping_saturation_N_s_per_m
            label = f"MSEA $b_{{sat}}$ (Rem. 7) = {value:g} N s/m"
            limits.append((value, label, LIMIT_STYLES["damping"]))
        _limit_lines(axis, limits)
        figures[stem] = finish(figure, axis, title, ylabel)
    if MSEA in logs:
        log = logs[MSEA]
        stem, title, ylabel = METRIC_PANEL
        figure = Figure(figsize=(8, 3.2), layout="constrained")
        axis = figure.add_subplot()
        for key, label in _METRIC_LINES:
            axis.plot(log.time_s, log.metric[key], lw=1.0, label=label, zorder=3)
        figures[stem] = finish(figure, axis, title, ylabel)
    return figures


def write_figures(logs: dict, summary: dict, out_dir: Path, scenario: ArmScenario) -> list:
    """Writes the arm figures (:func:`arm_figures`) as PNG files into ``out_dir``.

    Args:
        logs: ArmRunLog by controller name.
        summary: the arm job's summary.
        out_dir: the folder.
        scenario: the ArmScenario.

    Returns:
        The written paths: ``<stem>.png`` per figure.
    """
    out_dir = Path(out_dir)
    paths = []
    for stem, figure in arm_figures(logs, summary, scenario).items():
        path = out_dir / f"{stem}.png"
        figure.savefig(path, dpi=120)
        paths.append(path)
    return paths
