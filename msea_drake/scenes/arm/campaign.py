"""The 7-DOF arm scene for campaigns: ``run_sample`` and its default spread.

The default spread varies the human's motion and the sensing around the arm
scenario (``msea_drake/scenarios/arm.yaml``, docs/arm.md):

==========================================  =========================  ===========================
key                                         distribution               why
==========================================  =========================  ===========================
scene.human_path.period_s                   uniform [4.5, 8] s         hand speed 0.12-0.21 m/s
scene.human_path.phase_rad                  uniform [0.2, 0.9] rad     when the hand meets the TCP
scene.human_hold_stiffness_N_per_m          log-uniform [500, 2000]    how hard the human holds
estimator.sample_period_s                   log-uniform [5, 30] ms     T_s of eqs. (10)-(11)
sensor.noise_sigma_m                        normal 2 +- 1 mm in [0, 6]  range noise
sensor.dropout_probability                  uniform [0, 0.1]           lost samples
msea.safe_energy_J                          log-uniform [0.1, 0.4] J   E_SAFE along u
msea.safe_power_W                           log-uniform [0.25, 1] W    P_SAFE along u
reference.center_m                          choice of 3 (1/2, 1/4, 1/4)  hand, chest, head height
reference.amplitude_m                       choice of 2                the y sweep, or a lunge in x
==========================================  =========================  ===========================

The reference draws reach the chest and the head of the whole-body person
(``arm_whole_body.yaml``, docs/people.md; its x frequency makes the lunge
move, on ``arm.yaml`` the lunge only narrows the sweep). Each contact is
judged against the ISO/TS 15066 transient force limit of the body region it
hit (a region without a permitted contact: any contact), so a run's
``iso_within_limit`` is True when every contact respected its region's
limit. The arm has IC, SEA, SSM, PFL and MSEA; a campaign runs IC, SEA and
MSEA unless ``--controllers`` asks for more (``--controllers
IC,SEA,SSM,PFL,MSEA``).
"""

import math
from pathlib import Path

import numpy as np

from msea_drake.campaign.sampling import spread_from_data
from msea_drake.campaign.summary import job_reproduce_command
from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm
from msea_drake.scenes.arm.scenario import (
    ARM_CONTROLLER_NAMES,
    ARM_DEFAULT_CONTROLLERS,
    ArmScenario,
    load_arm_scenario,
)
from msea_drake.scenes.registry import register_scene

DEFAULT_SPREAD_DATA = {
    "parameters": {
        "scene.human_path.period_s": {"distribution": "uniform", "low": 4.5, "high": 8.0},
        "scene.human_path.phase_rad": {"distribution": "uniform", "low": 0.2, "high": 0.9},
        "scene.human_hold_stiffness_N_per_m": {
            "distribution": "log_uniform",
            "low": 500.0,
            "high": 2000.0,
        },
        "estimator.sample_period_s": {"distribution": "log_uniform", "low": 0.005, "high": 0.03},
        "sensor.noise_sigma_m": {
            "distribution": "normal",
            "mean": 0.002,
            "std": 0.001,
            "low": 0.0,
            "high": 0.006,
        },
        "sensor.dropout_probability": {"distribution": "uniform", "low": 0.0, "high": 0.1},
        "msea.safe_energy_J": {"distribution": "log_uniform", "low": 0.1, "high": 0.4},
        "msea.safe_power_W": {"distribution": "log_uniform", "low": 0.25, "high": 1.0},
        # The reference's height (the hand's, the chest's, the head's of the
        # whole-body person) and shape (the sweep along y; a lunge toward the
        # person, x to 0.80-0.82 m, where a scenario's x frequency is set):
        # every combination starts reachable with the TCP pointing down.
        "reference.center_m": {
            "distribution": "choice",
            "values": [[0.5, 0.0, 0.3], [0.58, 0.0, 0.42], [0.6, 0.0, 0.52]],
            "weights": [0.5, 0.25, 0.25],
        },
        "reference.amplitude_m": {
            "distribution": "choice",
            "values": [[0.0, 0.2, -0.03], [0.22, 0.1, -0.03]],
        },
    },
}

DEFAULT_SPREAD = spread_from_data(DEFAULT_SPREAD_DATA)


def arm_run_violations(scenario: ArmScenario, controller_name: str, metrics: dict) -> list:
    """The invariants of one arm run that must hold whatever was drawn.

    Args:
        scenario: the sample's arm scenario.
        controller_name: "IC", "SEA" or "MSEA".
        metrics: ``arm_metrics`` of the run.

    Returns:
        Dicts with ``name`` and ``message`` (empty when all hold): every
        logged signal finite, exactly one controller tick per plant step, and
        for MSEA the tank never below its floor epsilon (eq. 24).
    """
    violations = []
    if not metrics["all_finite"]:
        violations.append({"name": "finite", "message": "a logged signal is not finite"})
    ticks = metrics.get("controller_ticks_per_step")
    # The loggers' final publish may add one tick to a run of thousands.
    if ticks is not None and abs(ticks - 1.0) > 1e-3:
        violations.append(
            {"name": "one_tick_per_step", "message": f"{ticks:.4f} controller ticks per step"}
        )
    tank_J = metrics.get("min_tank_energy_J")
    floor_J = scenario.msea.min_tank_energy_J
    if controller_name == "MSEA" and tank_J is not None and tank_J < floor_J * (1.0 - 1e-9):
        violations.append(
            {"name": "tank_floor", "message": f"tank {tank_J:.4g} J below eps = {floor_J:.4g} J"}
        )
    return violations


def run_sample(scenario: ArmScenario, controller_name: str) -> dict:
    """Simulates one controller on the arm scene and returns its metrics.

    Args:
        scenario: a validated ArmScenario.
        controller_name: one of ``ARM_CONTROLLER_NAMES`` (the same diagram;
            only the law along u differs, and SSM's reference is time-scaled).

    Returns:
        ``msea_drake.scenes.arm.job.arm_metrics`` of the run, plus
        ``iso_body_region`` and ``iso_transient_force_limit_N`` (the region
        and limit of the contact with the largest peak-to-limit ratio, None
        without contact), ``iso_within_limit`` (every contact within its
        region's limit, None without contact) and ``violations``.
    """
    # Imported here: the job module pulls in matplotlib, which a worker
    # needs only for this.
    from msea_drake.scenes.arm.job import arm_metrics

    model = scenario.scene.contact_model
    built = build_arm_diagram(scenario, controller_name, contact_model=model)
    log = simulate_arm(built)
    metrics = arm_metrics(built, log, model)
    # A region without a permitted contact has a limit of 0 N: any contact
    # with it is the worst (ratio inf) and breaks iso_within_limit.
    contacts = [
        item
        for item in metrics.get("contacts") or []
        if np.isfinite(
            np.nan
            if item.get("transient_force_limit_N") is None
            else item["transient_force_limit_N"]
        )
    ]
    # The contact closest to (or furthest past) its region's limit speaks for
    # the run: its region and limit, and whether every contact kept within.
    worst = max(
        contacts,
        key=lambda item: (
            item["peak_force_N"] / item["transient_force_limit_N"]
            if item["transient_force_limit_N"] > 0.0
            else math.inf
        ),
        default=None,
    )
    metrics["iso_body_region"] = worst["body_region"] if worst else None
    metrics["iso_transient_force_limit_N"] = worst["transient_force_limit_N"] if worst else None
    metrics["iso_within_limit"] = (
        bool(all(item["respects_transient_limit"] for item in contacts)) if contacts else None
    )
    metrics["violations"] = arm_run_violations(scenario, controller_name, metrics)
    return metrics


def reproduce_command(scenario_path: Path, scenario, controller: str, out_dir: Path) -> str:
    """The ``msea-drake arm`` line that re-runs one sample's controller."""
    return job_reproduce_command("arm", scenario_path, scenario, controller, out_dir)


SCENE = register_scene(
    "arm",
    run_sample,
    default_spread=DEFAULT_SPREAD,
    controllers=ARM_CONTROLLER_NAMES,
    default_controllers=ARM_DEFAULT_CONTROLLERS,
    load_scenario=load_arm_scenario,
    description="7-DOF Panda, human hand and forearm on a soft hold, hydroelastic contact",
    reproduce_command=reproduce_command,
)
