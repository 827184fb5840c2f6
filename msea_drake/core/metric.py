"""The dynamic safety metric d, eq. (7), with Remarks 2 and 4.

d(t_k) = dbar(t_k) - (d_R(t_k) + d_O(t_k)), dbar = min(d_S, d_P).

- d_R is the robot's braking bubble (``msea_drake.core.braking``, eqs. 8-9).
  While the obstacle is perceived (d_S < d_P) it is computed from the closing
  speed estimated from the range window (Remark 2); otherwise from the
  robot's own velocity (Remark 4). The acceleration is the robot's own.
- d_O is the obstacle bubble (``msea_drake.core.bubble``, eq. 10) while
  perceived, its nominal dbar_O otherwise (Remark 4).
- d_S is the held 3-sigma estimate (``msea_drake.core.estimator``, eq. 11).

Fault policy (safe side): with no sample, or a non-finite d_S, or a NaN or
infinite sample count, the obstacle is assumed adjacent (d_S = 0), so d < 0
and the FSM expects a collision. A sample older than the estimator's
``max_sample_age_s`` is read as its estimate less what the gap can have
closed since it, (v_h + the robot's approach speed) times its age, never
below 0 (``msea_drake.core.estimator.unseen_distance_m``; adjacent at once
with ``unseen_human_speed_m_per_s`` None). Either way it is not perceived:
d_R and d_O take the robot's own speed (Remark 4). Speeds beyond 1000 m/s
and accelerations beyond 1000 a_m (glitches) are clipped, and d_S below -d_P
is raised to -d_P, so every output is finite for any input, including any
finite a_m > 0 (d_R saturates at ``MAX_BRAKING_DISTANCE_M``, at least d_P,
and d at the most negative float).
"""

import dataclasses
import math
import sys
from typing import NamedTuple

from msea_drake.core.braking import (
    DEFAULT_NAN_SPEED_M_PER_S,
    MAX_BRAKING_DISTANCE_M,
    BrakingLimits,
    braking_distance_m,
)
from msea_drake.core.bubble import ObstacleBubbleParams, obstacle_bubble_m
from msea_drake.core.estimator import EstimatorParams, unseen_distance_m

_MAX_SPEED_M_PER_S = 1000.0
_MOST_NEGATIVE_M = -sys.float_info.max
_new_tuple = tuple.__new__


def _clip(value: float, limit: float, nan_value: float) -> float:
    """Clips to [-limit, limit]; NaN becomes ``nan_value``."""
    if value != value:  # NaN
        return nan_value
    return min(max(value, -limit), limit)


class SafetyMetric(NamedTuple):
    """The parts of eq. (7) at one tick, all in m (speed in m/s).

    Attributes:
        safety_metric_m: d.
        perceived_distance_m: dbar = min(d_S, d_P).
        braking_distance_m: d_R.
        obstacle_bubble_m: d_O.
        available_distance_m: dbar - d_O, the room for Stage II braking.
        approach_speed_m_per_s: the speed d_R was computed with.
        perceived: True when the obstacle is within d_P with fresh data.
    """

    safety_metric_m: float
    perceived_distance_m: float
    braking_distance_m: float
    obstacle_bubble_m: float
    available_distance_m: float
    approach_speed_m_per_s: float
    perceived: bool


@dataclasses.dataclass(frozen=True)
class SafetyMetricParams:
    """What eq. (7) needs besides the measurements.

    Attributes:
        braking: a_m, j_m and T_R of the robot (eqs. 8-9).
        bubble: the obstacle bubble's K functions and dbar_O (eq. 10).
        estimator: T_s, d_P and the staleness limit of the range estimate.
    """

    braking: BrakingLimits
    bubble: ObstacleBubbleParams = dataclasses.field(default_factory=ObstacleBubbleParams)
    estimator: EstimatorParams = dataclasses.field(default_factory=EstimatorParams)

    def __post_init__(self):
        for name, kind in (
            ("braking", BrakingLimits),
            ("bubble", ObstacleBubbleParams),
            ("estimator", EstimatorParams),
        ):
            if not isinstance(getattr(self, name), kind):
                raise ValueError(
                    f"{name} = {getattr(self, name)!r} is not allowed: it must be a {kind.__name__}"
                )


def safety_metric(
    distance_estimate_m: float,
    closing_speed_m_per_s: float,
    num_samples: int,
    sample_age_s: float,
    robot_velocity_m_per_s: float,
    robot_acceleration_m_per_s2: float,
    params: SafetyMetricParams,
    max_acceleration_m_per_s2: float | None = None,
    bubble_memo: list | None = None,
) -> SafetyMetric:
    """Evaluates eq. (7).

    Args:
        distance_estimate_m: held d_S from eq. (11).
        closing_speed_m_per_s: held closing speed (positive: gap shrinks).
        num_samples: samples behind the estimate (0: no estimate).
        sample_age_s: time since the newest sample.
        robot_velocity_m_per_s: xdot_R along the approach direction.
        robot_acceleration_m_per_s2: xddot_R along the approach direction.
        params: limits and models.
        max_acceleration_m_per_s2: a_m = F_m,u / m_u of this tick along the
            contact axis (eq. 8), m/s^2; None uses ``params.braking``. A
            non-finite or non-positive value means the robot cannot brake
            along the axis: d_R is then taken as the perception range d_P,
            so d < 0 (collision expected). Any finite value > 0, down to
            5e-324, gives a finite d_R (saturated at
            ``MAX_BRAKING_DISTANCE_M`` when the stop is longer, then d < 0).
        bubble_memo: None, or [(speed, d_O)] of this obstacle's last eq. (10)
            evaluation with these ``params`` (start with [(nan, nan)]): d_O is
            reused when the speed is the same nonzero float (a perceived
            obstacle's closing speed is held for a sensor period), and the
            list is updated otherwise. The same value either way.

    Returns:
        The metric and its parts.
    """
    estimator = params.estimator
    # Read once: this runs every tick for every obstacle.
    range_m = estimator.perception_range_m
    if max_acceleration_m_per_s2 is None:
        a_max = params.braking.max_acceleration_m_per_s2
    elif 0.0 < max_acceleration_m_per_s2 < math.inf:
        a_max = max_acceleration_m_per_s2
    else:
        a_max = math.nan
    # Physically impossible magnitudes (a sensor glitch) are clipped so that
    # the metric stays finite: beyond 1000 a_m, or beyond 1000 m/s, d_R is
    # already far larger than any perception range (d < 0: collision expected).
    # NaN takes the braking module's worst case (see braking_distance_m).
    cannot_brake = a_max != a_max
    if cannot_brake:
        a_max = params.braking.max_acceleration_m_per_s2
    # _clip only where a value is out of range or NaN (the same result).
    acceleration_limit = 1000.0 * a_max
    if not -acceleration_limit <= robot_acceleration_m_per_s2 <= acceleration_limit:
        robot_acceleration_m_per_s2 = _clip(robot_acceleration_m_per_s2, acceleration_limit, a_max)
    if not -_MAX_SPEED_M_PER_S <= robot_velocity_m_per_s <= _MAX_SPEED_M_PER_S:
        robot_velocity_m_per_s = _clip(
            robot_velocity_m_per_s, _MAX_SPEED_M_PER_S, DEFAULT_NAN_SPEED_M_PER_S
        )
    # num_samples may arrive as a float from a state vector: NaN, inf or a
    # fraction below 1 count as "no estimate".
    fresh = (
        num_samples >= 1
        and num_samples != math.inf
        and sample_age_s <= estimator.max_sample_age_s
        and math.isfinite(distance_estimate_m)
    )
    # A distance below -d_P carries no more information than "adjacent"; the
    # clip keeps d finite for any finite glitch.
    if fresh:
        distance = max(distance_estimate_m, -range_m)
    else:
        # Stale: the last estimate less what the gap can have closed since
        # (0 without one, the fail-safe). Robot speed as clipped above.
        distance = unseen_distance_m(
            distance_estimate_m, num_samples, sample_age_s, robot_velocity_m_per_s, estimator
        )
    perceived = fresh and distance < range_m
    if perceived and num_samples >= 2 and math.isfinite(closing_speed_m_per_s):
        # Remark 2; an impossible closing speed is clipped like the robot's.
        speed = closing_speed_m_per_s
        if not -_MAX_SPEED_M_PER_S <= speed <= _MAX_SPEED_M_PER_S:
            speed = _clip(speed, _MAX_SPEED_M_PER_S, DEFAULT_NAN_SPEED_M_PER_S)
    else:
        speed = robot_velocity_m_per_s  # Remark 4.
    if perceived or not fresh:
        if bubble_memo is None:
            bubble = obstacle_bubble_m(speed, estimator.sample_period_s, params.bubble)
        else:
            # One tuple, read and replaced whole: a pair never mixes two
            # evaluations, even across threads.
            memo_speed, bubble = bubble_memo[0]
            if not (memo_speed == speed and speed != 0.0):  # (0.0 == -0.0: recompute)
                bubble = obstacle_bubble_m(speed, estimator.sample_period_s, params.bubble)
                bubble_memo[0] = (speed, bubble)
    else:
        bubble = params.bubble.nominal_bubble_m  # Remark 4.
    if cannot_brake:
        braking = range_m
    else:
        # Without an override a_max is the limits' own a_m: the call without
        # the keyword (cheaper) computes the same d_R.
        braking = (
            braking_distance_m(speed, robot_acceleration_m_per_s2, params.braking)
            if max_acceleration_m_per_s2 is None
            else braking_distance_m(
                speed, robot_acceleration_m_per_s2, params.braking, max_acceleration_m_per_s2=a_max
            )
        )
        if braking >= MAX_BRAKING_DISTANCE_M:
            # A saturated d_R (a stop too long for the cap, e.g. a_m =
            # 5e-324) must leave d < 0 whatever d_P is, as "cannot brake".
            braking = max(braking, range_m)
    perceived_distance = min(distance, range_m)
    metric = perceived_distance - (braking + bubble)  # eq. (7)
    if metric < _MOST_NEGATIVE_M:
        metric = _MOST_NEGATIVE_M  # d_R + d_O overflowed: saturate, still d < 0
    # tuple.__new__ (C) instead of the NamedTuple's generated constructor
    # (one more Python frame): this runs every tick for every obstacle.
    return _new_tuple(
        SafetyMetric,
        (
            metric,
            perceived_distance,
            braking,
            bubble,
            perceived_distance - bubble,
            speed,
            perceived,
        ),
    )


def _braking_upper_bound_m(speed: float, acceleration: float, a_max: float, limits) -> float:
    """An upper bound of ``braking_distance_m(speed, acceleration, limits, a_max)``.

    For the clipped, finite inputs of :func:`safety_metric` and a finite
    a_max > 0: U (t + T_R) bounds the sampled forward travel, where
    U = max(v0, 0) + max(a0, 0)^2 / (2 j_m) bounds the stop's forward speed
    and t = (|a0| + 2 a_m) / j_m + 2 U / a_m its duration (the braking
    module's overflow-free bound; eq. (9) adds at most U T_R). It is doubled,
    plus 1 nm, so that rounding, the pre-brake of |a0| > a_m and the smallest
    positive d_R of an underflowing closing stop stay below it. May be +inf
    (an overflow: no shortcut then).
    """
    return _upper_bound_m(
        speed, acceleration, a_max, limits.max_jerk_m_per_s3, limits.control_period_s
    )


def _upper_bound_m(speed, acceleration, a_max, j_m, period_s) -> float:
    rise = acceleration * (acceleration / (2.0 * j_m)) if acceleration > 0.0 else 0.0
    bound_speed = max(speed, 0.0) + rise
    duration_s = (abs(acceleration) + 2.0 * a_max) / j_m + 2.0 * (bound_speed / a_max) + period_s
    return 2.0 * (bound_speed * duration_s) + 1e-9


def critical_metric_constants(params: tuple) -> tuple:
    """Per obstacle what :func:`critical_safety_metric`'s shortcut reads.

    (d_P, max sample age, dbar_O, a_m of ``braking``, j_m, T_R), computed
    once per run instead of per tick.
    """
    return tuple(
        (
            p.estimator.perception_range_m,
            p.estimator.max_sample_age_s,
            p.bubble.nominal_bubble_m,
            p.braking.max_acceleration_m_per_s2,
            p.braking.max_jerk_m_per_s3,
            p.braking.control_period_s,
        )
        for p in params
    )


def critical_safety_metric(
    inputs,
    params: tuple,
    *,
    shortcut: bool = True,
    constants: tuple | None = None,
    bubble_memos: list | None = None,
) -> tuple[int, SafetyMetric]:
    """The critical obstacle of eq. (7): the first of least d, and its metric.

    Args:
        inputs: per obstacle i, the arguments of :func:`safety_metric`
            without ``params``: (d_S, closing speed, num_samples, sample age,
            robot velocity, robot acceleration, a_m or None).
        params: per obstacle its SafetyMetricParams.
        shortcut: False evaluates eq. (7) for every obstacle. True (the
            same result, bit for bit, tested) first evaluates every obstacle
            that is perceived, stale or without an estimate, then, for an
            obstacle seen beyond d_P with fresh data (d = d_P - (d_R +
            dbar_O), Remark 4, whose d_R along its own axis can still make it
            critical: it is not skipped for being far), eq. (7) only when the
            lower bound d_P - (U + dbar_O) of its d (U >= d_R:
            :func:`_braking_upper_bound_m`) does not already lose to the best
            so far (smaller d, or equal d and a smaller index, wins).
        constants: ``critical_metric_constants(params)`` (None: computed).
        bubble_memos: None, or per obstacle the ``bubble_memo`` of
            :func:`safety_metric` (a caller that keeps them between ticks
            saves eq. (10) while a closing speed is held).

    Returns:
        (index, its SafetyMetric). The shortcut relies on d never being NaN
        (safety_metric's outputs are finite for any input); a NaN d all the
        same makes it fall back to every obstacle in order.
    """
    if not shortcut:
        return _critical_in_order(inputs, params, bubble_memos)
    if bubble_memos is None:
        bubble_memos = (None,) * len(inputs)
    if constants is None:
        constants = critical_metric_constants(params)
    best = None
    best_value = 0.0
    best_index = 0
    far = None
    for i, row in enumerate(inputs):
        distance = row[0]
        num_samples = row[2]
        const = constants[i]
        if (
            num_samples >= 1
            and distance >= const[0]  # False for NaN
            and distance != math.inf
            and num_samples != math.inf
            and row[3] <= const[1]
        ):
            # Fresh, beyond d_P (max(d_S, -d_P) = d_S here): later.
            if far is None:
                far = [i]
            else:
                far.append(i)
            continue
        candidate = safety_metric(*row[:6], params[i], row[6], bubble_memos[i])
        value = candidate.safety_metric_m
        if value != value:
            return _critical_in_order(inputs, params)
        if best is None or value < best_value:
            best, best_value, best_index = candidate, value, i
    if far is None:
        return best_index, best
    for i in far:
        row = inputs[i]
        if best is not None:
            range_m, _, nominal_m, default_a_m, j_m, period_s = constants[i]
            a_max = row[6]
            if a_max is None:
                a_max = default_a_m
            if 0.0 < a_max < math.inf:
                # The inputs as safety_metric clips them; the speed is the
                # robot's (Remark 4).
                acceleration = _clip(row[5], 1000.0 * a_max, a_max)
                speed = _clip(row[4], _MAX_SPEED_M_PER_S, DEFAULT_NAN_SPEED_M_PER_S)
                if speed <= 0.0 and acceleration <= 0.0:
                    bound = 0.0  # d_R = 0 exactly (Remark 1)
                else:
                    bound = _upper_bound_m(speed, acceleration, a_max, j_m, period_s)
                if bound < MAX_BRAKING_DISTANCE_M:
                    lower = range_m - (bound + nominal_m)
                    if lower > best_value or (lower == best_value and i > best_index):
                        continue  # d >= lower: it cannot be the critical one
        candidate = safety_metric(*row[:6], params[i], row[6], bubble_memos[i])
        value = candidate.safety_metric_m
        if value != value:
            return _critical_in_order(inputs, params)
        if best is None or value < best_value or (value == best_value and i < best_index):
            best, best_value, best_index = candidate, value, i
    return best_index, best


def _critical_in_order(inputs, params: tuple, memos=None) -> tuple[int, SafetyMetric]:
    """Eq. (7) for every obstacle in order; the first of least d (NaN: critical)."""
    metric = None
    critical = 0
    for i, row in enumerate(inputs):
        candidate = safety_metric(*row[:6], params[i], row[6], None if memos is None else memos[i])
        # NaN d (never expected from safety_metric) counts as critical.
        if metric is None or not (candidate.safety_metric_m >= metric.safety_metric_m):
            metric, critical = candidate, i
    return critical, metric
