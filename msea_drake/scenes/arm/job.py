"""The arm job: IC, SEA, SSM, PFL and MSEA on an arm (default our Panda) next to a person.

``run_arm(...)`` is what ``msea-drake arm`` calls. It simulates the arm
scenario (``msea_drake/scenarios/arm.yaml``) once per controller in the
identical diagram (``msea_drake.scenes.arm.diagram.build_arm_diagram``), prints a
table and writes into the output folder:

- ``summary.json``: ``{"scenario", "contact_model", "controllers": {name: M},
  "claims", "claims_note", "versions"}``. M has the paper job's fields
  (``msea_drake.metrics.run_metrics``: peak force, impulse, RMSEs, energies,
  stage times, ...) computed on the arm's signals (force: the magnitude of
  the contact force on the human; tracking error: |p_ref - p_TCP|; energy,
  k and b: along u), plus ``closing_speed_at_contact_m_per_s`` (the largest
  closing speed along u at the first touch of a contact),
  ``effective_mass_at_contact_kg`` (m_u at that touch), for SSM
  ``path_time_lag_s`` (t - sigma at the end: the path time its time scaling
  gave up) and ``path_stopped_s`` (how long the path rate was 0), and ``contacts``:
  per contact the obstacle and ISO/TS 15066 body region hit, its transient
  force limit, whether the peak respected it, and the impact model's
  prediction (:func:`analyse_contact`); ``fault_latched`` (the
  ArmTaskController met a non-finite input and commanded its safe action);
  the energy books along u of :func:`push_books` (docs/arm.md, "A person who
  pushes"): ``person_work_J`` (the person's net work on the robot over the
  contacts, also per contact), ``person_injected_work_J`` (per contact the
  largest running sum of it, summed), ``robot_energy_stage3_J`` (the
  robot-attributable energy, its largest value in Stage III),
  ``energy_books_residual_J`` and ``rebound_speed_m_per_s``;
- figures (PNG): TCP tracking error, contact force, energy along u with
  E_max and E_SAFE, k and b along u, d and its parts, MSEA's stages shaded;
- ``replay.html``: a self-contained Meshcat replay of the MSEA run (capsule
  visuals, opens offline).

Free motion (``tracking_rmse_free_m``): the ticks at which the FSM (which
runs in every controller's diagram) reports Stage I and there is no
contact: the tracking the controllers are meant to compete on. The RMSE
over every contact-free tick is ``tracking_rmse_no_contact_m``. The free-motion
claims compare MSEA with IC and SEA on the ticks free in both runs
(:func:`paired_free_rmse_ratio`).

Before the first run, the scenario is checked against its model
(``msea_drake.scenes.arm.checks``, docs/robot_checks.md): a failed check
raises a one-line ScenarioError and nothing is simulated.

The job's parts are modules of their own, and this module re-exports their
names: the contact analysis (``msea_drake.scenes.arm.contact_analysis``), the
push books (``push_books``), the metrics of a run (``run_metrics``), the
table and figures (``figures``) and the replay (``replay``).
"""

from pathlib import Path
from typing import NamedTuple

from msea_drake.config import scenario_to_dict
from msea_drake.controllers.registry import MSEA
from msea_drake.scenes.arm.cases import case_claims
from msea_drake.scenes.arm.checks import check_arm_scenario
from msea_drake.scenes.arm.contact_analysis import (
    CONTACT_FORCE_THRESHOLD_N,
    IMPACT_WINDOW_S,
    MAX_SLIDING_RATIO,
    MIN_IMPACT_SPEED_M_PER_S,
    PRESSURE_SAMPLE_S,
    QUASI_STATIC_AFTER_S,
    STEADY_WINDOW_S,
    STOP_SPEED_M_PER_S,
    analyse_contact,
    clamping_metrics,
    contact_pressure,
)
from msea_drake.scenes.arm.diagram import build_arm_diagram
from msea_drake.scenes.arm.figures import (
    COLORS,
    STAGE_COLORS,
    STYLES,
    comparison_table,
    write_figures,
)
from msea_drake.scenes.arm.health import run_health
from msea_drake.scenes.arm.push_books import REBOUND_WINDOW_S, push_books
from msea_drake.scenes.arm.replay import MAX_REPLAY_BYTES, write_replay
from msea_drake.scenes.arm.run_log import simulate_arm
from msea_drake.scenes.arm.run_metrics import (
    NEAR_PERSON_M,
    arm_metrics,
    catch_up_ticks,
    free_motion_ticks,
    near_person_figures,
    paired_free_rmse_ratio,
    paired_free_rmse_ratios,
)
from msea_drake.scenes.arm.scenario import (
    ARM_CONTROLLER_NAMES,
    ARM_DEFAULT_CONTROLLERS,
    ArmScenario,
)
from msea_drake.summary_json import job_summary, run_controllers, write_job_outputs

__all__ = [
    "COLORS",
    "CONTACT_FORCE_THRESHOLD_N",
    "CONTROLLER_NAMES",
    "IMPACT_WINDOW_S",
    "MAX_REPLAY_BYTES",
    "MAX_SLIDING_RATIO",
    "MIN_IMPACT_SPEED_M_PER_S",
    "NEAR_PERSON_M",
    "PRESSURE_SAMPLE_S",
    "QUASI_STATIC_AFTER_S",
    "REBOUND_WINDOW_S",
    "STAGE_COLORS",
    "STEADY_WINDOW_S",
    "STOP_SPEED_M_PER_S",
    "STYLES",
    "ArmResult",
    "analyse_contact",
    "arm_metrics",
    "catch_up_ticks",
    "clamping_metrics",
    "comparison_table",
    "contact_pressure",
    "free_motion_ticks",
    "near_person_figures",
    "paired_free_rmse_ratio",
    "paired_free_rmse_ratios",
    "push_books",
    "run_arm",
    "write_figures",
    "write_replay",
]

#: The controllers the arm job can run (IC, SEA, SSM, PFL, MSEA).
CONTROLLER_NAMES = ARM_CONTROLLER_NAMES


class ArmResult(NamedTuple):
    """What :func:`run_arm` produced: the summary, the logs and the files."""

    summary: dict
    logs: dict
    paths: list


def run_arm(
    scenario: ArmScenario,
    out_dir: Path,
    *,
    controllers: tuple[str, ...] = ARM_DEFAULT_CONTROLLERS,
    contact_model: str | None = None,
    replay: bool = True,
    figures: bool = True,
    printer=print,
) -> ArmResult:
    """Runs the arm comparison and writes summary.json, figures and the replay.

    Args:
        scenario: the arm experiment.
        out_dir: output folder (created).
        controllers: a subset of ``CONTROLLER_NAMES`` (IC, SEA, SSM, PFL,
            MSEA); default IC, SEA, MSEA.
        contact_model: overrides the scenario's ("point", "hydroelastic", ...).
        replay: write replay.html of the MSEA run (when MSEA is run).
        figures: write the figures.
        printer: where progress and the table go.

    Returns:
        The summary, the logs and the written paths.

    Raises:
        ScenarioError: before anything is simulated, when the scenario
            fails a check against its model (``check_arm_scenario``:
            reach, collisions, gravity, sensing; docs/robot_checks.md).
    """
    check_arm_scenario(scenario)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    model = contact_model or scenario.scene.contact_model

    health = {}

    def run_one(name):
        built = build_arm_diagram(scenario, name, contact_model=model)
        log = simulate_arm(built)
        metrics = arm_metrics(built, log, model)
        health[name] = run_health(built, log, metrics)
        return log, metrics

    logs, metrics = run_controllers(controllers, run_one, scenario.duration_s, printer)
    claims, held, note = case_claims(
        metrics, scenario, paired_free_rmse=paired_free_rmse_ratios(logs)
    )
    summary = job_summary(
        scenario_to_dict(scenario), metrics, (claims, note), contact_model=model, case=scenario.case
    )
    summary["claims_hold"] = held
    # Whether each run did what an arm on a task must (scenes/arm/health.py).
    summary["health"] = {name: health[name] for name in metrics}
    paths = write_job_outputs(
        summary,
        comparison_table(summary),
        out_dir,
        printer,
        write_figures=(lambda: write_figures(logs, summary, out_dir, scenario))
        if figures
        else None,
        write_replay=(
            (lambda path: write_replay(scenario, path, contact_model=model))
            if replay and MSEA in controllers
            else None
        ),
    )
    return ArmResult(summary, logs, paths)
