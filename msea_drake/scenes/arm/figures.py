"""The arm job's printing and figures: the comparison table and the PNG figures.

:func:`comparison_table` is the text table ``msea-drake arm`` prints,
:func:`write_figures` the figures (TCP tracking error, contact force,
energy, k and b along u, MSEA's safety metric), MSEA's stages shaded. Moved
from ``msea_drake.scenes.arm.job``, which re-exports them.
"""

from pathlib import Path

from msea_drake.controllers.registry import MSEA, linestyles, tab_colors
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


def write_figures(logs: dict, summary: dict, out_dir: Path, scenario: ArmScenario) -> list:
    """The arm figures (PNG), MSEA's stages shaded (module doc)."""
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

    def each(axis, signal, ylabel):
        for name, log in logs.items():
            axis.plot(
                log.time_s,
                signal(log),
                color=COLORS.get(name),
                ls=STYLES.get(name, "-"),
                lw=1.0,
                label=name,
            )
        axis.set_ylabel(ylabel)
        axis.set_xlabel("time (s)")
        shade(axis)

    def place_legend(axis):
        # Outside the axes, past the limit labels: never on the data.
        axis.legend(
            loc="upper left",
            bbox_to_anchor=(1.09 if axis.texts else 1.01, 1.0),
            fontsize="small",
            frameon=False,
        )

    panels = {
        "tcp_tracking_error": (
            "TCP tracking error |p_ref - p_TCP| (m)",
            lambda log: log.tcp_error_m,
        ),
        "contact_force": ("contact force on the human (N)", lambda log: log.contact_force_N),
        "energy_along_u": (
            "energy along u (J)",
            lambda log: log.telemetry["total_energy_J"],
        ),
        "stiffness_along_u": ("k along u (N/m)", lambda log: log.telemetry["stiffness_N_per_m"]),
        "damping_along_u": ("b along u (N s/m)", lambda log: log.telemetry["damping_N_s_per_m"]),
    }
    out_dir = Path(out_dir)
    paths = []
    for stem, (ylabel, signal) in panels.items():
        figure = Figure(figsize=(8, 3.2), layout="constrained")
        axis = figure.add_subplot()
        each(axis, signal, ylabel)
        if stem == "energy_along_u":
            for value, label in (
                (scenario.msea.max_energy_J, "E_max"),
                (scenario.msea.safe_energy_J, "E_SAFE"),
            ):
                axis.axhline(value, color="0.3", ls="--", lw=0.8)
                axis.annotate(label, (1.0, value), xycoords=("axes fraction", "data"), fontsize=8)
        if stem == "contact_force":
            for metrics in summary["controllers"].values():
                for contact in metrics["contacts"]:
                    axis.axhline(contact["transient_force_limit_N"], color="0.5", ls=":", lw=0.8)
        place_legend(axis)
        path = out_dir / f"{stem}.png"
        figure.savefig(path, dpi=120)
        paths.append(path)
    if MSEA in logs:
        log = logs[MSEA]
        figure = Figure(figsize=(8, 3.2), layout="constrained")
        axis = figure.add_subplot()
        for key, label in (
            ("safety_metric_m", "d, eq. (7)"),
            ("perceived_distance_m", "dbar = min(d_S, d_P)"),
            ("braking_distance_m", "d_R"),
            ("obstacle_bubble_m", "d_O"),
        ):
            axis.plot(log.time_s, log.metric[key], lw=1.0, label=label)
        axis.set_ylabel("MSEA safety metric and its parts (m)")
        axis.set_xlabel("time (s)")
        shade(axis)
        place_legend(axis)
        path = out_dir / "safety_metric.png"
        figure.savefig(path, dpi=120)
        paths.append(path)
    return paths
