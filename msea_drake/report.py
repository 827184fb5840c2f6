"""Comparison table and the figures equivalent to the paper's Figs. 8-12."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt

CONTROLLER_COLORS = {"IC": "tab:blue", "SEA": "tab:orange", "MSEA": "tab:green"}
#: Limit lines (the paper draws its constraints in green; the MSEA curve is
#: green here, so the limits are dark green and dashed).
LIMIT_COLOR = "darkgreen"
STAGE_SHADES = {"II": ("gold", 0.30), "III": ("tab:red", 0.15)}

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
    """A fixed-width text table of the main metrics, one row per controller."""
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


def _shade_stages(axis, msea_metrics: dict | None) -> None:
    """Stage II/III shading and contact start/end lines of the MSEA run."""
    if not msea_metrics:
        return
    for item in msea_metrics.get("stage_intervals") or []:
        if item["stage"] in STAGE_SHADES:
            color, alpha = STAGE_SHADES[item["stage"]]
            axis.axvspan(item["start_s"], item["end_s"], color=color, alpha=alpha, lw=0)
    for start, end in msea_metrics.get("contact_intervals_s") or []:
        for time in (start, end):
            axis.axvline(time, color="tab:red", lw=0.8, ls="--")


def _figure(title: str, ylabel: str):
    figure, axis = plt.subplots(figsize=(9, 4.2), dpi=110)
    axis.set_title(title)
    axis.set_xlabel("time [s]")
    axis.set_ylabel(ylabel)
    axis.grid(True, alpha=0.3)
    return figure, axis


def _finish(figure, axis, path, note):
    axis.legend(loc="upper right", fontsize=8, framealpha=0.9)
    figure.text(0.01, 0.01, note, fontsize=7, color="0.35")
    figure.tight_layout(rect=(0, 0.03, 1, 1))
    figure.savefig(path)
    plt.close(figure)
    return path


SHADE_NOTE = "shaded: MSEA Stage II (yellow), Stage III (red); dashed: MSEA contact start/end"


def _plot_each(axis, logs: dict, signal, label_prefix: str = "") -> None:
    """One line per controller: ``signal(log)`` against time."""
    for name, log in logs.items():
        axis.plot(
            log.time_s, signal(log), color=CONTROLLER_COLORS[name], label=f"{label_prefix}{name}"
        )


def write_figures(logs: dict, summary: dict, out_dir, scenario) -> list:
    """Writes positions, force, energy, stiffness, damping and metric PNGs.

    Args:
        logs: RunLog by controller name.
        summary: the summary dict (for stage intervals and contacts).
        out_dir: a pathlib.Path folder.
        scenario: the Scenario (for the limit lines).

    Returns:
        The written paths.
    """
    msea = summary["controllers"].get("MSEA")
    any_log = next(iter(logs.values()))
    paths = []

    def new_figure(title, ylabel):
        figure, axis = _figure(title, ylabel)
        _shade_stages(axis, msea)
        return figure, axis

    def save(figure, axis, name):
        paths.append(_finish(figure, axis, out_dir / name, SHADE_NOTE))

    figure, axis = new_figure("Fig. 8: positions", "x [m]")
    axis.plot(any_log.time_s, any_log.reference_position_m, "k:", lw=1.2, label="x_V reference")
    axis.plot(
        any_log.time_s, any_log.obstacle_position_m, color="0.4", lw=1.5, label="x_O obstacle"
    )
    _plot_each(axis, logs, lambda log: log.robot_position_m, "x_R ")
    save(figure, axis, "positions.png")

    figure, axis = new_figure("Fig. 9: interaction force", "F_I [N]")
    _plot_each(axis, logs, lambda log: log.interaction_force_N)
    save(figure, axis, "interaction_force.png")

    figure, axis = new_figure("Fig. 10: total energy E_tot (eq. 5) and tank energy", "energy [J]")
    _plot_each(axis, logs, lambda log: log.telemetry["total_energy_J"], "E_tot ")
    if "MSEA" in logs:
        axis.plot(
            logs["MSEA"].time_s,
            logs["MSEA"].telemetry["tank_energy_J"],
            color="tab:purple",
            lw=1.2,
            ls="-.",
            label="tank H(s) MSEA",
        )
    axis.axhline(scenario.msea.max_energy_J, color=LIMIT_COLOR, lw=1.2, ls="-.", label="E_max")
    axis.axhline(scenario.msea.safe_energy_J, color=LIMIT_COLOR, lw=1.2, ls="--", label="E_SAFE")
    if "SEA" in logs:
        axis.axhline(
            scenario.sea.energy_limit_J, color="tab:orange", lw=0.8, ls=":", label="SEA limit"
        )
    save(figure, axis, "energy.png")

    figure, axis = new_figure("Fig. 11: stiffness k", "k [N/m]")
    _plot_each(axis, logs, lambda log: log.telemetry["stiffness_N_per_m"])
    save(figure, axis, "stiffness.png")

    figure, axis = new_figure("Fig. 12: damping b", "b [N s/m]")
    _plot_each(axis, logs, lambda log: log.telemetry["damping_N_s_per_m"])
    axis.axhline(
        scenario.msea.damping_saturation_N_s_per_m,
        color=LIMIT_COLOR,
        lw=1.2,
        ls="-.",
        label="b_sat (Remark 7)",
    )
    save(figure, axis, "damping.png")

    if "MSEA" in logs:
        log = logs["MSEA"]
        figure, axis = new_figure("MSEA safety metric d (eq. 7) and its parts", "[m]")
        for key, color, label in (
            ("safety_metric_m", "k", "d"),
            ("perceived_distance_m", "tab:blue", "dbar = min(d_S, d_P)"),
            ("braking_distance_m", "tab:red", "d_R"),
            ("obstacle_bubble_m", "tab:orange", "d_O"),
        ):
            axis.plot(log.time_s, log.metric[key], color=color, label=label)
        axis.axhline(0.0, color="0.3", lw=0.8)
        axis.set_ylim(-0.6, 1.7)
        save(figure, axis, "safety_metric.png")
    return paths
