"""The arm scene for campaigns: ``run_sample`` and its default spread.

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
hit (a region without a permitted contact: any contact), or, for a part
lying on the table (a clamp), its quasi-static limit, so a run's
``iso_within_limit`` is True when every contact respected the limit that
applies to it (``iso_within_transient_limit``: the transient limits
only). The arm has IC, SEA, SSM, PFL and MSEA; a campaign runs IC, SEA and
MSEA unless ``--controllers`` asks for more (``--controllers
IC,SEA,SSM,PFL,MSEA``).

The hard-case spread (``--spread hard_cases``, ``HARD_CASES_SPREAD``) draws
a case per sample, in turn (``case_draw: cycle``: sample i gets case i mod
5), each on its own packaged scenario (docs/arm.md, docs/campaigns.md "The
hard-case campaign"). The sensing and E_SAFE / P_SAFE keys are shared: they
mean the same in every case. The motion keys are drawn only where they keep
the case what it is:

=============  ===================  ==========================================
case           base scenario        keys drawn for it (besides the shared ones)
=============  ===================  ==========================================
transient      arm.yaml             human_path.period_s [4.5, 8] s, .phase_rad
                                    [0.2, 0.9], human_hold_stiffness_N_per_m
                                    [500, 2000] (the default spread's)
whole_body     arm_whole_body.yaml  the same three, reference.center_m (hand,
                                    chest or head height), .amplitude_m
                                    (sweep or lunge)
clamp          arm_clamp.yaml       reference.center_m: where the TCP comes
                                    down on the hand, x 0.47-0.53 m, y +-15 mm
push           arm_push.yaml        human_path.period_s [1.25, 2.4] s,
                                    human_hold_stiffness_N_per_m [2500, 1e4]
hover          arm_hover.yaml       human_path.period_s [2, 4] s, .phase_rad
                                    [0, 2 pi], .hand_extended_position_m x
                                    0.645, 0.65 or 0.655 m, the hold [500, 2000]
=============  ===================  ==========================================

Why these and not the others:

- transient: the default spread's hand motion; the reference stays at the
  hand's height, the sweep the hand crosses (the chest and head heights
  would only lift the sweep over the hand and forearm).
- whole_body: the chest and head heights and the lunge reach the
  whole-body person's other regions (chest, abdomen, upper arm, skull).
- clamp: the hand and forearm lie fixed on the table (no path: no path or
  hold draw); every landing point is on the hand's top, within 3 cm of its
  centre along its axis and 15 mm across (the radius is 3 cm), and the
  descent's speed and hold time stay the case file's (they are tied:
  ``hold_after_s`` = pi / omega).
- push: the person drives in at a peak pi * 0.39 m / T = 0.98-0.51 m/s
  (issue 19's 0.5-1.0 m/s) and holds 2.5-10 x IC's k along u, so the
  person, not the robot, sets the motion; the reference holds still.
- hover: the hand sways beside the sweep; its closest point is never
  nearer than the case file's 0.645 m (3 cm from the passing fingers).

Shared by every case: estimator.sample_period_s, sensor.noise_sigma_m,
sensor.dropout_probability, msea.safe_energy_J and msea.safe_power_W, as in
the default spread. Each run adds to ``arm_metrics`` the figures the
per-case summary needs (``run_sample``): the contacts within the limit that
applies to each (quasi-static for a part lying on the table, transient
otherwise), the worst contact, the robot-attributable Stage III energy over
the sample's E_SAFE and the stage sequence.
"""

import math
from pathlib import Path

import numpy as np

from msea_drake.controllers.registry import MSEA
from msea_drake.core.spread import spread_from_data
from msea_drake.run_records import job_reproduce_command
from msea_drake.scenes.arm.checks import check_arm_scenario, load_checked_arm_scenario
from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm
from msea_drake.scenes.arm.scenario import (
    ARM_CONTROLLER_NAMES,
    ARM_DEFAULT_CONTROLLERS,
    ArmScenario,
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

_PARAMETERS = DEFAULT_SPREAD_DATA["parameters"]
#: Keys that mean the same in every case: the sensing, E_SAFE and P_SAFE.
SHARED_KEYS = (
    "estimator.sample_period_s",
    "sensor.noise_sigma_m",
    "sensor.dropout_probability",
    "msea.safe_energy_J",
    "msea.safe_power_W",
)
#: The default spread's hand motion (the transient reach).
_HAND_MOTION = {
    key: _PARAMETERS[key]
    for key in (
        "scene.human_path.period_s",
        "scene.human_path.phase_rad",
        "scene.human_hold_stiffness_N_per_m",
    )
}

HARD_CASES_SPREAD_DATA = {
    "parameters": {key: _PARAMETERS[key] for key in SHARED_KEYS},
    "case_draw": "cycle",
    "cases": {
        "transient": {"scenario": "arm.yaml", "parameters": dict(_HAND_MOTION)},
        "whole_body": {
            "scenario": "arm_whole_body.yaml",
            "parameters": {
                **_HAND_MOTION,
                "reference.center_m": _PARAMETERS["reference.center_m"],
                "reference.amplitude_m": _PARAMETERS["reference.amplitude_m"],
            },
        },
        "clamp": {
            # The hand lies at (0.5, 0, 0.03) m along x (capsule R 3 cm,
            # L 10 cm): each landing point is within 3 cm of its centre along
            # its axis and 15 mm across it, on the hand's top.
            "scenario": "arm_clamp.yaml",
            "parameters": {
                "reference.center_m": {
                    "distribution": "choice",
                    "values": [
                        [0.5, 0.0, 0.15],
                        [0.47, 0.0, 0.15],
                        [0.53, 0.0, 0.15],
                        [0.5, 0.015, 0.15],
                        [0.5, -0.015, 0.15],
                    ],
                },
            },
        },
        "push": {
            "scenario": "arm_push.yaml",
            "parameters": {
                # The 0.39 m stroke's peak speed pi * 0.39 / T: 0.98-0.51 m/s.
                "scene.human_path.period_s": {
                    "distribution": "uniform",
                    "low": 1.25,
                    "high": 2.4,
                },
                "scene.human_hold_stiffness_N_per_m": {
                    "distribution": "log_uniform",
                    "low": 2500.0,
                    "high": 10000.0,
                },
            },
        },
        "hover": {
            "scenario": "arm_hover.yaml",
            "parameters": {
                "scene.human_path.period_s": {"distribution": "uniform", "low": 2.0, "high": 4.0},
                "scene.human_path.phase_rad": {
                    "distribution": "uniform",
                    "low": 0.0,
                    "high": 2.0 * math.pi,
                },
                "scene.human_path.hand_extended_position_m": {
                    "distribution": "choice",
                    "values": [[0.645, 0.0, 0.28], [0.65, 0.0, 0.28], [0.655, 0.0, 0.28]],
                },
                "scene.human_hold_stiffness_N_per_m": _PARAMETERS[
                    "scene.human_hold_stiffness_N_per_m"
                ],
            },
        },
    },
}

#: The hard-case spread: a case per sample, in turn (module docstring).
HARD_CASES_SPREAD = spread_from_data(HARD_CASES_SPREAD_DATA)


def arm_run_violations(scenario: ArmScenario, controller_name: str, metrics: dict) -> list:
    """The invariants of one arm run that must hold whatever was drawn.

    Args:
        scenario: the sample's arm scenario.
        controller_name: one of ``ARM_CONTROLLER_NAMES`` (the controller
            table, ``msea_drake.controllers.registry``).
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
    if controller_name == MSEA and tank_J is not None and tank_J < floor_J * (1.0 - 1e-9):
        violations.append(
            {"name": "tank_floor", "message": f"tank {tank_J:.4g} J below eps = {floor_J:.4g} J"}
        )
    return violations


#: A sample's run past this wall time (s) is stopped and recorded as the
#: sample's error: 5-10 x a whole-body or depth-camera run's 30-60 s on
#: these machines, so that one draw that makes the contact solver crawl
#: cannot hold a worker (issue 29's search met two over 15 minutes).
SAMPLE_WALL_TIME_LIMIT_S = 300.0


def run_sample(scenario: ArmScenario, controller_name: str) -> dict:
    """Simulates one controller on the arm scene and returns its metrics.

    Args:
        scenario: a validated ArmScenario.
        controller_name: one of ``ARM_CONTROLLER_NAMES`` (the same diagram;
            only the law along u differs, and SSM's reference is time-scaled).

    Returns:
        ``msea_drake.scenes.arm.job.arm_metrics`` of the run, plus
        ``iso_body_region`` and ``iso_transient_force_limit_N`` (the region
        of the contact with the largest ratio of peak to the limit that
        applies to it, and that region's transient limit; None without
        contact), ``iso_force_limit_N`` and ``iso_limit_kind`` (that limit:
        "quasi_static" for a clamped part, lying on the table, else
        "transient"), ``iso_within_limit`` (every contact within the limit
        that applies to it, None without contact),
        ``iso_within_transient_limit`` (every contact within its region's
        transient limit) and ``violations``.
    """
    # Imported here: the job module pulls in matplotlib, which a worker
    # needs only for this.
    from msea_drake.scenes.arm.job import arm_metrics

    model = scenario.scene.contact_model
    built = build_arm_diagram(scenario, controller_name, contact_model=model)
    log = simulate_arm(built, wall_time_limit_s=SAMPLE_WALL_TIME_LIMIT_S)
    metrics = arm_metrics(built, log, model)
    # A region without a permitted contact has a limit of 0 N: any contact
    # with it is the worst (ratio inf) and breaks iso_within_limit.
    contacts = [
        item
        for item in metrics.get("contacts") or []
        if np.isfinite(
            np.nan
            if item.get("applicable_force_limit_N") is None
            else item["applicable_force_limit_N"]
        )
    ]
    # The contact closest to (or furthest past) the limit that applies to it
    # speaks for the run: the quasi-static one for a clamped part (ISO/TS
    # 15066's clamping case), the transient one otherwise.
    worst = max(
        contacts,
        key=lambda item: (
            item["peak_force_N"] / item["applicable_force_limit_N"]
            if item["applicable_force_limit_N"] > 0.0
            else math.inf
        ),
        default=None,
    )
    metrics["iso_body_region"] = worst["body_region"] if worst else None
    metrics["iso_transient_force_limit_N"] = worst["transient_force_limit_N"] if worst else None
    metrics["iso_force_limit_N"] = worst["applicable_force_limit_N"] if worst else None
    metrics["iso_limit_kind"] = (
        ("quasi_static" if worst["clamped"] else "transient") if worst else None
    )
    metrics["iso_within_limit"] = (
        bool(all(item["respects_applicable_limit"] for item in contacts)) if contacts else None
    )
    metrics["iso_within_transient_limit"] = (
        bool(all(item["respects_transient_limit"] for item in contacts)) if contacts else None
    )
    metrics.update(case_figures(scenario, metrics))
    metrics["violations"] = arm_run_violations(scenario, controller_name, metrics)
    return metrics


def case_figures(scenario: ArmScenario, metrics: dict) -> dict:
    """The per-run figures of the hard-case summary (flat, campaign columns).

    Args:
        scenario: the sample's arm scenario (its E_SAFE).
        metrics: ``arm_metrics`` of the run.

    Returns:
        ``contacts_within_applicable_limit`` (contacts whose peak is within
        the limit that applies to them: quasi-static for a part lying on the
        table, transient otherwise), the worst contact by peak over that
        limit (``worst_contact_*``: part, region, peak N, limit N, clamped,
        closing speed m/s, stage at the touch, start s; None without
        contact), ``robot_energy_stage3_over_safe`` (the push books'
        robot-attributable Stage III energy over E_SAFE, None without Stage
        III) and ``stage_sequence`` (e.g. "I-II-III-I", None without stages).
    """
    contacts = metrics.get("contacts") or []

    def over_limit(item):
        limit_N = item.get("applicable_force_limit_N")
        return item["peak_force_N"] / limit_N if limit_N else math.inf

    worst = max(contacts, key=over_limit, default=None)
    energy_J = metrics.get("robot_energy_stage3_J")
    intervals = metrics.get("stage_intervals") or []
    return {
        "contacts_within_applicable_limit": sum(
            bool(item.get("respects_applicable_limit")) for item in contacts
        ),
        "worst_contact_obstacle": worst["obstacle"] if worst else None,
        "worst_contact_body_region": worst["body_region"] if worst else None,
        "worst_contact_peak_force_N": worst["peak_force_N"] if worst else None,
        "worst_contact_applicable_limit_N": worst.get("applicable_force_limit_N")
        if worst
        else None,
        "worst_contact_clamped": worst.get("clamped") if worst else None,
        "worst_contact_closing_speed_m_per_s": worst.get("closing_speed_m_per_s")
        if worst
        else None,
        "worst_contact_stage_at_touch": worst.get("stage_at_touch") if worst else None,
        "worst_contact_start_s": worst.get("start_s") if worst else None,
        "robot_energy_stage3_over_safe": None
        if energy_J is None
        else energy_J / scenario.msea.safe_energy_J,
        "stage_sequence": "-".join(item["stage"] for item in intervals) if intervals else None,
    }


def reproduce_command(scenario_path: Path, scenario, controller: str, out_dir: Path) -> str:
    """The ``msea-drake arm`` line that re-runs one sample's controller."""
    return job_reproduce_command("arm", scenario_path, scenario, controller, out_dir)


SCENE = register_scene(
    "arm",
    run_sample,
    default_spread=DEFAULT_SPREAD,
    controllers=ARM_CONTROLLER_NAMES,
    default_controllers=ARM_DEFAULT_CONTROLLERS,
    # The base scenario is checked against its model at load (bad input,
    # exit 2), before any sample is drawn around it.
    load_scenario=load_checked_arm_scenario,
    description="an arm from its model file (default: the 7-DOF Panda), a person's hand and"
    " forearm or whole body, hydroelastic contact",
    reproduce_command=reproduce_command,
    spreads={"hard_cases": HARD_CASES_SPREAD},
    # A searched scenario that `msea-drake arm` would refuse is not a finding.
    check_sample=check_arm_scenario,
)
