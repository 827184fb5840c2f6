"""Stage transition rule of the multi-stage controller (Fig. 7, Remark 8).

Fig. 7 is missing from the paper; ``docs/interpretation.md`` fixes
the table implemented by :func:`next_stage`:

=========  =====================================================  =========
from       condition                                               to
=========  =====================================================  =========
I          |F_I| >= F_delta                                        III
I          d <= 0                                                  II
II         |F_I| >= F_delta                                        III
II         d >= d_delta                                            I
III        |F_I| < F_delta / 2 and d < d_delta                     II
III        |F_I| < F_delta / 2 and d >= d_delta                    I
=========  =====================================================  =========

Remark 8's dead-zones d_delta and F_delta give hysteresis. On top of it, a
minimum dwell time (default 50 ms) applies to transitions towards a *less*
conservative stage (II -> I, III -> II, III -> I) only: entering Stage II or
III is a safety reaction and is never delayed. A non-finite d is read as
"collision expected" (d = -inf) and a non-finite F_I as "in contact": faults
fall to the more conservative stage.
"""

import dataclasses
import enum
import math

from msea_drake.core.validation import require_non_negative, require_positive


class Stage(enum.IntEnum):
    """The three stages of Section II.B; the values are used on Drake ports."""

    FREE_MOTION = 1
    COLLISION_EXPECTED = 2
    AT_CONTACT = 3


@dataclasses.dataclass(frozen=True)
class StageSwitchingParams:
    """Thresholds of Remark 8.

    Attributes:
        distance_margin_m: d_delta > 0: Stage II is left for Stage I only once
            the safety metric d (eq. 7) has recovered to d >= d_delta.
        force_margin_N: F_delta > 0: contact is declared at |F_I| >= F_delta
            and released below F_delta / 2.
        min_dwell_s: >= 0; minimum time in a stage before a transition to a
            less conservative one.
    """

    distance_margin_m: float = 0.1
    force_margin_N: float = 0.5
    min_dwell_s: float = 0.05

    def __post_init__(self):
        require_positive("distance_margin_m", self.distance_margin_m)
        require_positive("force_margin_N", self.force_margin_N)
        require_non_negative("min_dwell_s", self.min_dwell_s)


def next_stage(
    stage: Stage,
    time_in_stage_s: float,
    safety_metric_m: float,
    interaction_force_N: float,
    params: StageSwitchingParams,
) -> Stage:
    """Applies the transition table once.

    Args:
        stage: the current stage.
        time_in_stage_s: time since the last switch (s).
        safety_metric_m: d of eq. (7), in m.
        interaction_force_N: F_I (N, any sign; its magnitude is used).
        params: thresholds.

    Returns:
        The stage for the next control period.
    """
    if not math.isfinite(safety_metric_m):
        safety_metric_m = -math.inf
    force_N = abs(interaction_force_N) if math.isfinite(interaction_force_N) else math.inf
    in_contact = force_N >= params.force_margin_N
    dwell_done = time_in_stage_s >= params.min_dwell_s
    if stage == Stage.FREE_MOTION:
        if in_contact:
            return Stage.AT_CONTACT
        if safety_metric_m <= 0.0:
            return Stage.COLLISION_EXPECTED
        return stage
    if stage == Stage.COLLISION_EXPECTED:
        if in_contact:
            return Stage.AT_CONTACT
        if safety_metric_m >= params.distance_margin_m and dwell_done:
            return Stage.FREE_MOTION
        return stage
    # Stage.AT_CONTACT
    if force_N < 0.5 * params.force_margin_N and dwell_done:
        if safety_metric_m < params.distance_margin_m:
            return Stage.COLLISION_EXPECTED
        return Stage.FREE_MOTION
    return stage
