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

One I -> II -> I cycle per approach (Remark 8, interpretation.md): an
*approach* begins when the obstacle is out of the perception range with fresh
data (dbar = d_P) or at a contact (entry into Stage III) and lasts until the
next such moment. Within one approach Stage II is left for Stage I after the
dwell ``min_dwell_s`` once; a later entry into Stage II on the same approach
is held for at least ``repeat_hold_s`` (or until the contact, III, or the end
of the approach). Without this memory a sensor that drops 60 % of its
samples made the robot cycle I -> II -> I fourteen times on two approaches
(stale data reads as "obstacle adjacent", fresh data as "clear"), each cycle
a stiffness drop and a 0.2 s blend back. The hold bounds the cycling at one
cycle per ``repeat_hold_s``; holding to the end of the approach instead (the
first reading of this rule, ``repeat_hold_s`` = 1e6) kept the robot in Stage
II, at k_0, for as long as a hand hovered within d_P: seconds, at 2.2 times
IC's tracking error (docs/interpretation.md, "A hand that hovers").

An approach also ends when the obstacle recedes: a fresh perceived distance
(dbar of eq. 11, the 3-sigma lower bound) at least d_delta above the least
fresh one of this approach. Stale and missing data never end it (they read as
distance 0, and only fresh readings count), and a hand hovering within d_P
keeps its least distance within d_delta, so both are still held. Without this
end a hand that moved away kept the robot held in Stage II, with k falling
towards 0 against the growing lag (eq. (20)'s stiffness, the eq. (17) ramp's
target, caps the spring energy along u at E_SAFE), until the hand left d_P:
on one shipped third-party arm (seed 0) 0.46 s of standing still while d rose
from 0.02 to 0.28 m, the arm 0.36 m behind its reference at the return, which
made MSEA's free-motion RMSE 1.27 x IC's on that seed and 0.6-0.96 x on
others (docs/robots.md, "Why the tracking swung with the seed").
:func:`step_fsm` keeps that memory in :class:`FsmState`; :func:`next_stage`
is the memory-less table (its ``allow_return_to_free_motion`` argument is
what the memory decides).
"""

import dataclasses
import enum
import math
from typing import NamedTuple

from msea_drake.core.validation import require_in_range, require_non_negative, require_positive


class Stage(enum.IntEnum):
    """The three stages of Section II.B; the values are used on Drake ports."""

    FREE_MOTION = 1
    COLLISION_EXPECTED = 2
    AT_CONTACT = 3


# The members, bound once: an IntEnum member look-up goes through the enum
# class on every use, and next_stage runs every tick.
_FREE_MOTION = Stage.FREE_MOTION
_COLLISION_EXPECTED = Stage.COLLISION_EXPECTED
_AT_CONTACT = Stage.AT_CONTACT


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
        repeat_hold_s: the dwell (s) in Stage II before a second or later
            return to Stage I within one approach (module doc), in
            [min_dwell_s, 1e6]; 1e6: no second return until the approach ends.
    """

    distance_margin_m: float = 0.1
    force_margin_N: float = 0.5
    min_dwell_s: float = 0.05
    repeat_hold_s: float = 0.5

    def __post_init__(self):
        require_positive("distance_margin_m", self.distance_margin_m)
        require_positive("force_margin_N", self.force_margin_N)
        require_non_negative("min_dwell_s", self.min_dwell_s)
        require_in_range("repeat_hold_s", self.repeat_hold_s, self.min_dwell_s, 1e6)


def next_stage(
    stage: Stage,
    time_in_stage_s: float,
    safety_metric_m: float,
    interaction_force_N: float,
    params: StageSwitchingParams,
    *,
    allow_return_to_free_motion: bool = True,
) -> Stage:
    """Applies the transition table once.

    Args:
        stage: the current stage.
        time_in_stage_s: time since the last switch (s); NaN counts as "the
            dwell is not over" (no relaxing transition).
        safety_metric_m: d of eq. (7), in m.
        interaction_force_N: F_I (N, any sign; its magnitude is used).
        params: thresholds.
        allow_return_to_free_motion: False: II -> I needs the longer dwell
            ``params.repeat_hold_s`` (this approach has had its I -> II -> I
            cycle, see the module doc).

    Returns:
        The stage for the next control period.
    """
    if not math.isfinite(safety_metric_m):
        safety_metric_m = -math.inf
    force_N = abs(interaction_force_N) if math.isfinite(interaction_force_N) else math.inf
    in_contact = force_N >= params.force_margin_N
    dwell_done = time_in_stage_s >= params.min_dwell_s
    if stage == _FREE_MOTION:
        if in_contact:
            return _AT_CONTACT
        if safety_metric_m <= 0.0:
            return _COLLISION_EXPECTED
        return stage
    if stage == _COLLISION_EXPECTED:
        if in_contact:
            return _AT_CONTACT
        held_s = params.min_dwell_s if allow_return_to_free_motion else params.repeat_hold_s
        if safety_metric_m >= params.distance_margin_m and time_in_stage_s >= held_s:
            return _FREE_MOTION
        return stage
    # Stage.AT_CONTACT
    if force_N < 0.5 * params.force_margin_N and dwell_done:
        if safety_metric_m < params.distance_margin_m:
            return _COLLISION_EXPECTED
        return _FREE_MOTION
    return stage


class FsmState(NamedTuple):
    """What the stage FSM carries from one tick to the next.

    Attributes:
        stage: the current stage (a ``Stage`` value).
        entry_time_s: when it was entered (s).
        num_switches: stage switches so far.
        returns_this_approach: II -> I returns since the approach began
            (0 or 1, see the module doc).
        closest_distance_m: the least fresh perceived distance dbar of this
            approach (m); inf before its first fresh reading.
    """

    stage: int = int(Stage.FREE_MOTION)
    entry_time_s: float = 0.0
    num_switches: int = 0
    returns_this_approach: int = 0
    closest_distance_m: float = math.inf


def step_fsm(
    state: FsmState,
    time_s: float,
    safety_metric_m: float,
    interaction_force_N: float,
    params: StageSwitchingParams,
    *,
    obstacle_clear: bool,
    fresh_distance_m: float = math.inf,
) -> FsmState:
    """One FSM tick with the one-cycle-per-approach memory (module doc).

    Args:
        state: the state after the previous tick.
        time_s: now (s).
        safety_metric_m: d of eq. (7), in m.
        interaction_force_N: F_I (N).
        params: thresholds.
        obstacle_clear: True when the obstacle is beyond the perception range
            with fresh data (``SafetyMetric.perceived_distance_m >= d_P``):
            the approach is over. A stale or missing estimate is not clear.
        fresh_distance_m: dbar (m) when the obstacle is within the perception
            range with fresh data (``SafetyMetric.perceived``), else inf (no
            reading: nothing is learnt). A reading d_delta above the
            approach's least one ends the approach (the obstacle recedes).

    Returns:
        The new state (``state`` itself when nothing changed).
    """
    closest_m = state.closest_distance_m
    if obstacle_clear:
        returns = 0
        closest_m = math.inf
    else:
        returns = int(state.returns_this_approach)
        if math.isfinite(fresh_distance_m):  # NaN or inf: no reading.
            if fresh_distance_m >= closest_m + params.distance_margin_m:
                returns = 0  # the obstacle recedes: this approach is over.
                closest_m = fresh_distance_m
            elif fresh_distance_m < closest_m:
                closest_m = fresh_distance_m
    try:
        stage = Stage(int(state.stage))
    except (ValueError, OverflowError):
        stage = Stage.AT_CONTACT  # corrupted state: the conservative stage.
    new_stage = next_stage(
        stage,
        time_s - state.entry_time_s,
        safety_metric_m,
        interaction_force_N,
        params,
        allow_return_to_free_motion=returns < 1,
    )
    if new_stage == stage:
        if (
            returns == state.returns_this_approach
            and stage == state.stage
            and closest_m == state.closest_distance_m
        ):
            return state
        return state._replace(
            stage=int(stage), returns_this_approach=returns, closest_distance_m=closest_m
        )
    if new_stage == Stage.AT_CONTACT:
        returns = 0  # a contact ends the approach.
        closest_m = math.inf
    elif stage == Stage.COLLISION_EXPECTED and new_stage == Stage.FREE_MOTION:
        returns += 1
    return FsmState(int(new_stage), float(time_s), int(state.num_switches) + 1, returns, closest_m)
