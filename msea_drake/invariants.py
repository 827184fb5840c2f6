"""Closed-loop invariants of a 1-DOF run: what must hold whatever the scenario.

:func:`check_run` takes a :class:`~msea_drake.scenes.slider.diagram.RunLog` (from
``msea_drake.scenes.slider.diagram.simulate``) and its Scenario and returns the
violations of:

- ``finite``: every logged signal is finite;
- ``control_force``: |F_C| <= F_m;
- ``tank_floor`` (MSEA): H >= eps (eqs. 22-24 with the budgeted gate);
- ``stage3_energy`` (MSEA): E_tot <= 1.05 E_SAFE in Stage III wherever the
  controller can act, i.e. where the kinetic energy alone is below E_SAFE
  (eq. 20 can then choose k; above it k = 0 and only the contact brakes);
- ``dwell`` (MSEA): no two stage switches within the dwell time unless the
  second one enters a more conservative stage (Remark 8);
- ``repeat_hold`` (MSEA): within one approach, every II -> I return after
  the first waited at least ``msea.switching.repeat_hold_s`` in Stage II, an
  approach ending at a contact (Stage III), when the obstacle is seen
  beyond the perception range with fresh data, or when it recedes (a fresh
  perceived distance d_delta above the approach's least one) (Remark 8, see
  ``msea_drake.core.fsm``).

:func:`check_pair` compares two runs' summaries (``msea_drake.metrics.
run_metrics``): MSEA's peak interaction force must not exceed IC's.

The API is small and stable on purpose (campaign runners call it): both
functions return a list of :class:`Violation`, empty when everything holds.
"""

import dataclasses
import itertools
import math

import numpy as np

from msea_drake.core.fsm import Stage

#: Stage III energy may exceed E_SAFE by this factor (discrete-time overshoot).
STAGE3_ENERGY_FACTOR = 1.05

# Relative slack of the |F_C| <= F_m and H >= eps tests: float rounding only.
_ROUNDING = 1e-9


@dataclasses.dataclass(frozen=True)
class Violation:
    """One broken invariant.

    Attributes:
        name: which invariant (see the module doc), e.g. "tank_floor".
        time_s: when it first broke (s); NaN for a cross-run check.
        value: the offending value (its unit is the invariant's).
        limit: the bound it broke.
        message: one human-readable sentence.
    """

    name: str
    time_s: float
    value: float
    limit: float
    message: str


def _first(mask: np.ndarray) -> int | None:
    indices = np.flatnonzero(mask)
    return int(indices[0]) if indices.size else None


def _check_finite(log) -> list[Violation]:
    signals = {
        "robot_position_m": log.robot_position_m,
        "robot_velocity_m_per_s": log.robot_velocity_m_per_s,
        "interaction_force_N": log.interaction_force_N,
        **{f"telemetry.{name}": values for name, values in log.telemetry.items()},
        **{f"metric.{name}": values for name, values in log.metric.items()},
    }
    violations = []
    for name, values in signals.items():
        index = _first(~np.isfinite(values))
        if index is not None:
            violations.append(
                Violation(
                    "finite",
                    float(log.time_s[min(index, log.time_s.size - 1)]),
                    float(values[index]),
                    math.inf,
                    f"{name} is not finite at t = {log.time_s[index]:.3f} s",
                )
            )
    return violations


def _check_force(scenario, log) -> list[Violation]:
    limit = scenario.robot.max_force_N
    force = np.abs(log.telemetry["force_N"])
    index = _first(force > limit * (1.0 + _ROUNDING))
    if index is None:
        return []
    return [
        Violation(
            "control_force",
            float(log.time_s[index]),
            float(force[index]),
            limit,
            f"|F_C| = {force[index]:.6g} N > F_m = {limit:.6g} N",
        )
    ]


def _switches(stage: np.ndarray) -> np.ndarray:
    return np.flatnonzero(np.diff(stage)) + 1


def _check_msea(scenario, log) -> list[Violation]:
    violations = []
    msea = scenario.msea
    time_s = log.time_s
    stage = np.rint(log.telemetry["applied_stage"]).astype(int)
    period_s = scenario.robot.control_period_s

    tank = log.telemetry["tank_energy_J"]
    eps = msea.min_tank_energy_J
    index = _first(tank < eps - _ROUNDING * max(eps, 1.0))
    if index is not None:
        violations.append(
            Violation(
                "tank_floor",
                float(time_s[index]),
                float(tank[index]),
                eps,
                f"H = {tank[index]:.6g} J < eps = {eps:.6g} J",
            )
        )

    limit = STAGE3_ENERGY_FACTOR * msea.safe_energy_J
    kinetic = 0.5 * scenario.robot.mass_kg * log.robot_velocity_m_per_s**2
    can_act = (stage == int(Stage.AT_CONTACT)) & (kinetic <= msea.safe_energy_J)
    energy = log.telemetry["total_energy_J"]
    index = _first(can_act & (energy > limit))
    if index is not None:
        violations.append(
            Violation(
                "stage3_energy",
                float(time_s[index]),
                float(energy[index]),
                limit,
                f"E_tot = {energy[index]:.6g} J in Stage III > 1.05 E_SAFE = {limit:.6g} J",
            )
        )

    dwell_s = msea.switching.min_dwell_s
    switches = _switches(stage)
    for previous, current in itertools.pairwise(switches):
        gap_s = time_s[current] - time_s[previous]
        safer = stage[current] > stage[current - 1]
        if gap_s < dwell_s - 0.5 * period_s and not safer:
            violations.append(
                Violation(
                    "dwell",
                    float(time_s[current]),
                    float(gap_s),
                    dwell_s,
                    f"switch {stage[current - 1]} -> {stage[current]} only {gap_s * 1e3:.1f} ms"
                    f" after the previous one (dwell {dwell_s * 1e3:.0f} ms)",
                )
            )
            break

    violations += _check_cycles(scenario, log, stage)
    return violations


def _approach_ends(scenario, log, stage: np.ndarray) -> np.ndarray:
    """Per tick: True where an approach ends by what is perceived (clear or receding).

    Replays the FSM's memory from the logged metric: an approach ends when
    the obstacle is seen beyond d_P with fresh data, or a fresh perceived
    distance is d_delta above the least fresh one since the approach began
    (at a contact, at such an end, or at the start).
    """
    distance = log.metric["perceived_distance_m"]
    # (A log without the flag, e.g. a hand-made one, has no fresh reading.)
    fresh = np.asarray(log.metric.get("perceived", np.zeros(stage.size))) > 0.5
    clear = distance >= scenario.estimator.perception_range_m
    margin_m = scenario.msea.switching.distance_margin_m
    ends = np.zeros(stage.size, dtype=bool)
    closest_m = math.inf
    for tick in range(stage.size):
        if clear[tick]:
            ends[tick] = True
            closest_m = math.inf
        elif fresh[tick] and math.isfinite(distance[tick]):
            if distance[tick] >= closest_m + margin_m:
                ends[tick] = True
                closest_m = distance[tick]
            else:
                closest_m = min(closest_m, distance[tick])
        if tick and stage[tick] == int(Stage.AT_CONTACT) and stage[tick - 1] != stage[tick]:
            closest_m = math.inf
    return ends


def _check_cycles(scenario, log, stage: np.ndarray) -> list[Violation]:
    clear = _approach_ends(scenario, log, stage)
    hold_s = scenario.msea.switching.repeat_hold_s
    period_s = float(log.time_s[1] - log.time_s[0]) if log.time_s.size > 1 else 0.0
    returns = 0
    for index in _switches(stage):
        # As the FSM's memory: a clear view or a receding obstacle since the
        # last switch, or a contact, starts a new approach.
        old, new = stage[index - 1], stage[index]
        if clear[_previous_switch(stage, index) : index + 1].any():
            returns = 0
        if new == int(Stage.AT_CONTACT):
            returns = 0
        elif old == int(Stage.COLLISION_EXPECTED) and new == int(Stage.FREE_MOTION):
            returns += 1
            held_s = log.time_s[index] - log.time_s[_previous_switch(stage, index)]
            if returns > 1 and held_s < hold_s - 0.5 * period_s:
                return [
                    Violation(
                        "repeat_hold",
                        float(log.time_s[index]),
                        float(held_s),
                        hold_s,
                        f"return {returns} II -> I on one approach at t ="
                        f" {log.time_s[index]:.3f} s after {held_s * 1e3:.0f} ms in Stage II"
                        f" (a later return waits {hold_s * 1e3:.0f} ms)",
                    )
                ]
    return []


def _previous_switch(stage: np.ndarray, index: int) -> int:
    earlier = np.flatnonzero(np.diff(stage[:index])) + 1
    return int(earlier[-1]) if earlier.size else 0


def check_run(scenario, log) -> list[Violation]:
    """The invariants of one run (see the module doc).

    Args:
        scenario: the Scenario the run was built from.
        log: its RunLog.

    Returns:
        The violations, each invariant reported at most once (its first
        occurrence), in the order of the module doc; empty when all hold.
    """
    violations = _check_finite(log) + _check_force(scenario, log)
    stage = log.telemetry["applied_stage"]
    if np.any(np.rint(stage) > 0):
        violations += _check_msea(scenario, log)
    return violations


def check_pair(msea_summary: dict, ic_summary: dict, *, rel_tol: float = 0.0) -> list[Violation]:
    """Cross-run invariant: MSEA's peak interaction force <= IC's.

    Args:
        msea_summary: ``run_metrics`` of the MSEA run.
        ic_summary: ``run_metrics`` of the IC run of the same scenario.
        rel_tol: allowed relative excess (0: none).

    Returns:
        A one-element list when MSEA's peak exceeds IC's by more than
        ``rel_tol``, else empty.
    """
    msea_peak = msea_summary["peak_interaction_force_N"]
    ic_peak = ic_summary["peak_interaction_force_N"]
    limit = ic_peak * (1.0 + rel_tol)
    if msea_peak <= limit:
        return []
    return [
        Violation(
            "peak_force_vs_ic",
            math.nan,
            float(msea_peak),
            float(limit),
            f"MSEA peak |F_I| = {msea_peak:.4f} N > IC's {ic_peak:.4f} N",
        )
    ]
