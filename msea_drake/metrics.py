"""Run metrics for the comparison table and ``summary.json``.

All metrics are computed from a :class:`msea_drake.scenes.slider.diagram.RunLog`
(signals sampled every control period). Contact is F_I != 0 (eq. 2: the
force is exactly zero without penetration).
"""

import numpy as np

from msea_drake.core.fsm import Stage

#: |F_I| above which a sample counts as contact (N); far below F_delta.
CONTACT_FORCE_THRESHOLD_N = 1e-6

STAGE_NAMES = {
    int(Stage.FREE_MOTION): "I",
    int(Stage.COLLISION_EXPECTED): "II",
    int(Stage.AT_CONTACT): "III",
}


def intervals(mask: np.ndarray, time_s: np.ndarray, period_s: float) -> list[list[float]]:
    """[start, end] times (s) of the runs of True in a sampled mask."""
    if mask.size == 0:
        return []
    padded = np.concatenate([[False], mask, [False]]).astype(int)
    edges = np.flatnonzero(np.diff(padded))
    return [
        [float(time_s[start]), float(time_s[end - 1] + period_s)]
        for start, end in zip(edges[::2], edges[1::2], strict=True)
    ]


def stage_intervals(stage: np.ndarray, time_s: np.ndarray, period_s: float) -> list[dict]:
    """Consecutive stage intervals: [{"stage": "II", "start_s":, "end_s":}, ...]."""
    result = []
    if stage.size == 0:
        return result
    change = np.flatnonzero(np.diff(stage) != 0) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [stage.size]])
    for start, end in zip(starts, ends, strict=True):
        result.append(
            {
                "stage": STAGE_NAMES.get(int(stage[start]), str(int(stage[start]))),
                "start_s": float(time_s[start]),
                "end_s": float(time_s[end - 1] + period_s),
            }
        )
    return result


def _max_or_none(values: np.ndarray):
    return float(np.max(values)) if values.size else None


def run_metrics(log, period_s: float) -> dict:
    """The documented per-controller metrics of ``summary.json``.

    Args:
        log: a RunLog.
        period_s: the log period (s).

    Returns:
        A JSON-ready dict (see the README's "summary.json" section).
    """
    time_s = log.time_s
    force = log.interaction_force_N
    contact = np.abs(force) > CONTACT_FORCE_THRESHOLD_N
    error = log.reference_position_m - log.robot_position_m
    energy = log.telemetry["total_energy_J"]
    applied_stage = np.rint(log.telemetry["applied_stage"]).astype(int)
    has_stages = bool(np.any(applied_stage > 0))
    free = ~contact
    metrics = {
        "peak_interaction_force_N": float(np.max(np.abs(force))),
        "contact_impulse_Ns": float(np.sum(np.abs(force)) * period_s),
        "tracking_rmse_m": float(np.sqrt(np.mean(error**2))),
        "tracking_rmse_free_m": float(np.sqrt(np.mean(error[free] ** 2))) if free.any() else None,
        "max_energy_in_contact_J": _max_or_none(energy[contact]),
        "max_energy_stage3_J": None,
        "stage_time_s": None,
        "stage_switches": 0,
        "min_tank_energy_J": None,
        "peak_control_force_N": float(np.max(np.abs(log.telemetry["force_N"]))),
        "contact_intervals_s": intervals(contact, time_s, period_s),
        "stage_intervals": None,
        "all_finite": bool(
            all(np.all(np.isfinite(values)) for values in log.telemetry.values())
            and all(np.all(np.isfinite(values)) for values in log.metric.values())
            and np.all(np.isfinite(log.robot_position_m))
            and np.all(np.isfinite(force))
        ),
        # Measurements and inputs out of their physical range, counted by the
        # stack (msea_drake.diagrams.msea_stack.input_fault_counts).
        "input_faults": dict(log.input_faults),
        "wall_time_s": float(log.wall_time_s),
        "sim_time_s": float(time_s[-1] - time_s[0]) if time_s.size else 0.0,
    }
    if has_stages:
        in_stage3 = applied_stage == int(Stage.AT_CONTACT)
        metrics["max_energy_stage3_J"] = _max_or_none(energy[in_stage3])
        metrics["stage_time_s"] = {
            name: float(np.count_nonzero(applied_stage == value) * period_s)
            for value, name in STAGE_NAMES.items()
        }
        metrics["stage_switches"] = int(np.count_nonzero(np.diff(applied_stage)))
        metrics["min_tank_energy_J"] = float(np.min(log.telemetry["tank_energy_J"]))
        metrics["stage_intervals"] = stage_intervals(applied_stage, time_s, period_s)
    return metrics
