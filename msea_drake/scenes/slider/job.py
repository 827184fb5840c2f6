"""The paper job: run IC, SEA, MSEA (and the SSM baseline) on a scenario and write the results.

``run_paper(...)`` is what ``msea-drake paper`` calls. It writes into the
output folder:

- ``summary.json``: ``{"scenario": ..., "controllers": {name: M, ...},
  "claims": ..., "versions": ...}``, one M per controller run (IC, SEA, SSM,
  MSEA, the table's order) from :func:`msea_drake.metrics.run_metrics`;
- the figure PNGs equivalent to the paper's Figs. 8-12 (and the MSEA
  safety metric);
- ``replay.html``: a self-contained Meshcat replay of the MSEA run.
"""

import math
from pathlib import Path
from typing import NamedTuple

from msea_drake.controllers.registry import IC, MSEA, SEA
from msea_drake.metrics import run_metrics
from msea_drake.report import comparison_table, write_figures
from msea_drake.scenes.slider.diagram import build_slider_diagram, simulate
from msea_drake.scenes.slider.scenario import CONTROLLER_NAMES, Scenario, scenario_to_dict
from msea_drake.summary_json import job_summary, run_controllers, write_job_outputs

#: The claims of Section V, in summary.json's "claims" (each None when n/a).
CLAIM_NAMES = (
    "msea_peak_force_over_ic",
    "msea_free_rmse_over_ic",
    "msea_free_rmse_over_sea",
    "msea_stage3_energy_over_safe",
)


def _ratio(numerator, denominator, what: str, notes: list):
    """numerator / denominator, or None with a note saying why."""
    if numerator is None or denominator is None:
        notes.append(f"{what}: not measured in this run")
        return None
    if not denominator > 0.0 or not math.isfinite(denominator):
        notes.append(f"{what}: the reference value is {denominator!r}")
        return None
    return numerator / denominator


def paper_claims(controllers: dict, safe_energy_J: float) -> tuple[dict, str | None]:
    """The paper's Section V claims, evaluated on the metrics.

    Args:
        controllers: the per-controller metrics (``run_metrics``).
        safe_energy_J: E_SAFE.

    Returns:
        (claims, note): every name of ``CLAIM_NAMES``, None where it cannot be
        evaluated, and a note saying why (None when every claim is defined).
        E.g. a run that ends before the first contact has no peak force to
        compare and no Stage III.
    """
    # The claims are the paper's: about IC, SEA and MSEA only (SSM, when
    # run, is an extra column of the table).
    ic, sea, msea = (controllers.get(name) for name in (IC, SEA, MSEA))
    notes = []
    claims = dict.fromkeys(CLAIM_NAMES)
    contact = any(metrics["contact_intervals_s"] for metrics in controllers.values())
    if not contact:
        notes.append("no contact in the run (too short?): the contact claims are not defined")
    if ic and msea:
        if contact:
            claims["msea_peak_force_over_ic"] = _ratio(
                msea["peak_interaction_force_N"],
                ic["peak_interaction_force_N"],
                "msea_peak_force_over_ic",
                notes,
            )
        claims["msea_free_rmse_over_ic"] = _ratio(
            msea["tracking_rmse_free_m"],
            ic["tracking_rmse_free_m"],
            "msea_free_rmse_over_ic",
            notes,
        )
    else:
        notes.append("msea_peak_force_over_ic, msea_free_rmse_over_ic: need IC and MSEA")
    if sea and msea:
        claims["msea_free_rmse_over_sea"] = _ratio(
            msea["tracking_rmse_free_m"],
            sea["tracking_rmse_free_m"],
            "msea_free_rmse_over_sea",
            notes,
        )
    else:
        notes.append("msea_free_rmse_over_sea: needs SEA and MSEA")
    if msea and msea["max_energy_stage3_J"] is not None:
        claims["msea_stage3_energy_over_safe"] = msea["max_energy_stage3_J"] / safe_energy_J
    elif msea:
        notes.append("msea_stage3_energy_over_safe: MSEA never reached Stage III")
    return claims, ("; ".join(notes) if notes else None)


class PaperResult(NamedTuple):
    """What ``run_paper`` produced.

    Attributes:
        summary: the dict written to summary.json.
        logs: the RunLog of each controller.
        paths: every file written.
    """

    summary: dict
    logs: dict
    paths: list


def run_paper(
    scenario: Scenario,
    out_dir: Path,
    *,
    controllers: tuple[str, ...] = CONTROLLER_NAMES,
    replay: bool = True,
    figures: bool = True,
    meshcat=None,
    printer=print,
) -> PaperResult:
    """Runs the comparison and writes summary.json, figures and the replay.

    Args:
        scenario: the experiment (seed and duration included).
        out_dir: output folder (created).
        controllers: subset of ``CONTROLLER_NAMES`` (IC, SEA, SSM, MSEA);
            the claims compare IC, SEA and MSEA.
        replay: write replay.html (needs MSEA in controllers).
        figures: write the PNG figures.
        meshcat: an existing Meshcat to show the MSEA run in (the replay is
            recorded there); None creates a private one on localhost.
        printer: where progress and the table go.

    Returns:
        The summary (also written to summary.json), the logs and the paths.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    period_s = scenario.robot.control_period_s

    def run_one(name):
        log = simulate(build_slider_diagram(scenario, name))
        return log, run_metrics(log, period_s)

    logs, metrics = run_controllers(controllers, run_one, scenario.duration_s, printer)
    summary = job_summary(
        scenario_to_dict(scenario), metrics, paper_claims(metrics, scenario.msea.safe_energy_J)
    )
    paths = write_job_outputs(
        summary,
        comparison_table(summary),
        out_dir,
        printer,
        write_figures=(lambda: write_figures(logs, summary, out_dir, scenario))
        if figures
        else None,
        write_replay=(
            (lambda path: write_replay(scenario, path, meshcat=meshcat))
            if replay and MSEA in controllers
            else None
        ),
    )
    return PaperResult(summary, logs, paths)


def write_replay(scenario: Scenario, path: Path, *, meshcat=None, controller: str = MSEA):
    """Records one run in Meshcat and saves it as a self-contained HTML file.

    Without ``meshcat`` the recording uses a private Meshcat whose server
    lives only as long as this call: Drake's "listening at http://..." log
    line is silenced for it, since nobody can connect to it in time (the
    replay file is the result).
    """
    from msea_drake.diagrams.meshcat_server import start_meshcat

    if meshcat is None:
        meshcat = start_meshcat(port=0, quiet=True)
    built = build_slider_diagram(scenario, controller, meshcat=meshcat)
    simulate(built, record=True)
    Path(path).write_text(meshcat.StaticHtml())
    return Path(path)
