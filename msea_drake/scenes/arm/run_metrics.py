"""The arm job's metrics of a run: the per-controller fields of ``summary.json``.

:func:`arm_metrics` gathers a run's figures (``msea_drake.scenes.arm.job``'s
module doc lists them), from the contact analysis
(``msea_drake.scenes.arm.contact_analysis``) and the push books
(``msea_drake.scenes.arm.push_books``); here too: the free-motion ticks and
the paired free-motion RMSE ratios of the tracking claims, and the figures
near the person (the catch-up after Stage II). Moved from
``msea_drake.scenes.arm.job``, which re-exports them.
"""

import numpy as np

from msea_drake.controllers.registry import IC, MSEA, SEA
from msea_drake.core.fsm import Stage
from msea_drake.metrics import STAGE_NAMES, intervals, stage_intervals
from msea_drake.scenes.arm.contact_analysis import (
    CONTACT_FORCE_THRESHOLD_N,
    analyse_contact,
    clamping_metrics,
)
from msea_drake.scenes.arm.handles import ArmDiagram
from msea_drake.scenes.arm.push_books import push_books
from msea_drake.scenes.arm.run_log import ArmRunLog

#: "Near the person" for the catch-up figures: the critical obstacle's
#: perceived distance dbar below this (m), as issue 19's measurement reads it.
NEAR_PERSON_M = 0.10


def catch_up_ticks(log: ArmRunLog, perception_range_m: float) -> np.ndarray:
    """Per tick: the FSM reports Stage I after a Stage II or III of the same approach.

    The catch-up after Stage II (docs/arm.md): from a tick in Stage II or III
    until the critical obstacle is next seen beyond the perception range d_P
    (dbar >= d_P), the Stage I ticks. A first approach, in Stage I since
    the person was last out of range, is free tracking, not a catch-up.

    Args:
        log: the run.
        perception_range_m: d_P (m).
    """
    stage = np.rint(log.stage).astype(int)
    clear = log.metric["perceived_distance_m"] >= perception_range_m
    after = np.zeros(stage.size, dtype=bool)
    visited = False
    for tick in range(stage.size):
        if clear[tick]:
            visited = False
        elif stage[tick] != int(Stage.FREE_MOTION):
            visited = True
        after[tick] = visited
    return after & (stage == int(Stage.FREE_MOTION))


def near_person_figures(log: ArmRunLog, contact: np.ndarray, perception_range_m: float) -> dict:
    """What a controller carries toward the person while near, not touching.

    Near: the critical obstacle's perceived distance dbar < ``NEAR_PERSON_M``
    and no contact. The closing speed is the true one along that obstacle's
    u (v_u - u . v_H, from the plant, not the estimator's noisy one). The
    energy along u (the law's E_tot = 1/2 m_u v_u^2 + 1/2 k e^2) counts on
    the ticks that close in only: energy that moves the robot away from the
    person along u can reach them only by turning back, and then the spring
    pulls toward them, where Stage I's limit applies (docs/arm.md, "The
    catch-up after Stage II").

    Args:
        log: the run.
        contact: per tick, True where a contact force acts.
        perception_range_m: d_P (m), where an approach ends
            (:func:`catch_up_ticks`).

    Returns:
        ``near_energy_toward_J`` (closing ticks), ``near_energy_J`` (every
        near tick, either direction) and ``near_closing_speed_m_per_s`` over
        every near tick, ``stage1_*`` over those the FSM called Stage I,
        ``catch_up_*`` over the Stage I ticks of a catch-up
        (:func:`catch_up_ticks`) (None where there are no such ticks), and
        ``max_energy_J`` over the run.
    """
    critical = np.rint(log.task["critical_obstacle"]).astype(int)
    ticks = np.arange(critical.size)
    axes = log.axes[critical, :, ticks]
    closing = log.contact_axes[critical, 3, ticks] - np.einsum(
        "ij,ij->i", axes, log.obstacle_velocities_m_per_s[critical, :, ticks]
    )
    energy = log.telemetry["total_energy_J"]
    near = (log.metric["perceived_distance_m"] < NEAR_PERSON_M) & ~contact
    stage1 = near & (np.rint(log.stage).astype(int) == int(Stage.FREE_MOTION))
    catch_up = near & catch_up_ticks(log, perception_range_m)
    figures = {"max_energy_J": float(energy.max())}
    for prefix, mask in (("near", near), ("stage1_near", stage1), ("catch_up_near", catch_up)):
        toward = mask & (closing > 0.0)
        figures[f"{prefix}_energy_toward_J"] = float(energy[toward].max()) if toward.any() else None
        figures[f"{prefix}_energy_J"] = float(energy[mask].max()) if mask.any() else None
        figures[f"{prefix}_closing_speed_m_per_s"] = (
            float(closing[mask].max()) if mask.any() else None
        )
    return figures


def free_motion_ticks(log: ArmRunLog) -> np.ndarray:
    """The run's free-motion ticks (T,) bool: its FSM reports Stage I, no contact."""
    contact = log.contact_force_N > CONTACT_FORCE_THRESHOLD_N
    return (np.rint(log.stage).astype(int) == int(Stage.FREE_MOTION)) & ~contact


def paired_free_rmse_ratio(log: ArmRunLog, baseline: ArmRunLog) -> float | None:
    """RMSE of |p_ref - p_TCP| of ``log`` over ``baseline``'s, on the ticks free in both.

    The paired comparison of the free-motion tracking claims (docs/arm.md,
    "The free-motion tracking claim"): each run's own free ticks differ
    (IC spends longer pressed into the hand, MSEA longer in Stage II), so
    their own-tick RMSEs weigh different moments of the same sweep. On the
    ticks at which both runs are in free motion the two errors are compared
    tick for tick.

    Args:
        log: the run judged (MSEA).
        baseline: the run it is compared with (IC or SEA), same scenario and
            control period.

    Returns:
        The ratio, or None when no tick is free in both or the baseline's
        RMSE there is 0.
    """
    if log.time_s.shape != baseline.time_s.shape:
        raise ValueError(
            "paired_free_rmse_ratio: the two runs must have the same ticks,"
            f" got {log.time_s.size} and {baseline.time_s.size}"
        )
    both = free_motion_ticks(log) & free_motion_ticks(baseline)
    if not both.any():
        return None
    ours = float(np.sqrt(np.mean(log.tcp_error_m[both] ** 2)))
    theirs = float(np.sqrt(np.mean(baseline.tcp_error_m[both] ** 2)))
    return ours / theirs if theirs > 0.0 else None


def paired_free_rmse_ratios(logs: dict) -> dict:
    """{IC: MSEA/IC, SEA: MSEA/SEA} of :func:`paired_free_rmse_ratio` for the runs present."""
    msea = logs.get(MSEA)
    if msea is None:
        return {}
    return {name: paired_free_rmse_ratio(msea, logs[name]) for name in (IC, SEA) if name in logs}


def arm_metrics(built: ArmDiagram, log: ArmRunLog, contact_model: str) -> dict:
    """The per-controller metrics of the arm's ``summary.json`` (module doc)."""
    time_s = log.time_s
    period_s = float(time_s[1] - time_s[0])
    force = log.contact_force_N
    contact = force > CONTACT_FORCE_THRESHOLD_N
    error = log.tcp_error_m
    energy = log.telemetry["total_energy_J"]
    applied_stage = np.rint(log.telemetry["applied_stage"]).astype(int)
    fsm_stage = np.rint(log.stage).astype(int)
    free = free_motion_ticks(log)
    no_contact = ~contact
    guard_force = log.task["neighbour_guard_force_N"]
    edges = np.flatnonzero(np.diff(np.concatenate(([0], contact.astype(int), [0]))))
    contacts = [
        analyse_contact(built, log, int(a), int(b), contact_model)
        for a, b in zip(edges[::2], edges[1::2], strict=True)
    ]
    fastest = max(contacts, key=lambda item: item["closing_speed_m_per_s"], default=None)
    has_stages = bool(np.any(applied_stage > 0))
    books = push_books(log, (applied_stage if has_stages else fsm_stage) == int(Stage.AT_CONTACT))
    for contact_entry, work in zip(contacts, books.pop("contact_person_work_J"), strict=True):
        contact_entry["person_work_J"] = work
    metrics = {
        "peak_interaction_force_N": float(force.max()) if force.size else 0.0,
        "contact_impulse_Ns": float(force.sum() * period_s),
        "tracking_rmse_m": float(np.sqrt(np.mean(error**2))),
        "tracking_rmse_free_m": float(np.sqrt(np.mean(error[free] ** 2))) if free.any() else None,
        "tracking_rmse_no_contact_m": float(np.sqrt(np.mean(error[no_contact] ** 2)))
        if no_contact.any()
        else None,
        "max_energy_in_contact_J": float(energy[contact].max()) if contact.any() else None,
        "max_energy_stage3_J": None,
        "stage_time_s": None,
        "stage_switches": 0,
        "min_tank_energy_J": None,
        "peak_control_force_N": float(np.abs(log.telemetry["force_N"]).max()),
        "contact_intervals_s": intervals(contact, time_s, period_s),
        "stage_intervals": None,
        "all_finite": bool(
            all(np.isfinite(values).all() for values in log.telemetry.values())
            and all(np.isfinite(values).all() for values in log.task.values())
            and np.isfinite(log.robot_position_rad).all()
            and np.isfinite(force).all()
        ),
        "fault_latched": log.fault_latched,
        "input_faults": dict(log.input_faults),
        "wall_time_s": float(log.wall_time_s),
        "sim_time_s": float(time_s[-1] - time_s[0]),
        "controller_ticks_per_step": log.ticks / log.steps if log.steps else None,
        "closing_speed_at_contact_m_per_s": fastest["closing_speed_m_per_s"] if fastest else None,
        "effective_mass_at_contact_kg": fastest["effective_mass_at_contact_kg"]
        if fastest
        else None,
        "contacts": contacts,
        "all_contacts_respect_transient_limit": all(
            item["respects_transient_limit"] for item in contacts
        ),
        **books,
        **near_person_figures(log, contact, built.scenario.estimator.perception_range_m),
        "all_contacts_respect_applicable_limit": all(
            item["respects_applicable_limit"] for item in contacts
        ),
        "clamping": clamping_metrics(built, log, contacts),
        # MSEA's neighbour guard (msea_drake.core.neighbour_guard): how long
        # and how hard it held back an approach to a non-critical obstacle.
        "neighbour_guard_time_s": float(np.count_nonzero(guard_force > 0.0) * period_s),
        "neighbour_guard_peak_force_N": float(guard_force.max()) if guard_force.size else 0.0,
        # MSEA's Stage III kinetic guard (msea_drake.core.kinetic_guard): how
        # long it damped the arm, and the arm's largest kinetic energy there.
        "kinetic_guard_time_s": float(
            np.count_nonzero(log.task["kinetic_guard_rate_per_s"] > 0.0) * period_s
        ),
        "max_kinetic_energy_stage3_J": None,
    }
    if log.time_scaling is not None:
        # SSM: how much of the path it gave up (sigma behind t at the end),
        # and how long the path stood still.
        scaling = log.time_scaling
        metrics["path_time_lag_s"] = float(time_s[-1] - scaling["path_time_s"][-1])
        metrics["path_stopped_s"] = float(np.count_nonzero(scaling["rate"] <= 0.0) * period_s)
    if has_stages:
        in_stage3 = applied_stage == int(Stage.AT_CONTACT)
        if in_stage3.any():
            metrics["max_kinetic_energy_stage3_J"] = float(
                log.task["kinetic_energy_J"][in_stage3].max()
            )
        metrics["max_energy_stage3_J"] = float(energy[in_stage3].max()) if in_stage3.any() else None
        metrics["stage_time_s"] = {
            name: float(np.count_nonzero(applied_stage == value) * period_s)
            for value, name in STAGE_NAMES.items()
        }
        metrics["stage_switches"] = int(np.count_nonzero(np.diff(applied_stage)))
        metrics["min_tank_energy_J"] = float(log.telemetry["tank_energy_J"].min())
        metrics["stage_intervals"] = stage_intervals(applied_stage, time_s, period_s)
    return metrics
