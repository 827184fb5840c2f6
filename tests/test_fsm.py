"""Tests of the stage transition rule, Fig. 7 / Remark 8 (msea_drake.core.fsm)."""

import math

import numpy as np
import pytest

from msea_drake.core.fsm import FsmState, Stage, StageSwitchingParams, next_stage, step_fsm

PARAMS = StageSwitchingParams()  # d_delta = 0.1 m, F_delta = 0.5 N, dwell 50 ms
D_DELTA = PARAMS.distance_margin_m
F_DELTA = PARAMS.force_margin_N
DWELL = PARAMS.min_dwell_s
STAGE_I, STAGE_II, STAGE_III = Stage.FREE_MOTION, Stage.COLLISION_EXPECTED, Stage.AT_CONTACT
LONG_S = 10.0  # time in stage well past the dwell

# Every row of the table in fsm.py's docstring, with inputs on and around
# the thresholds (d in m, F_I in N), plus the "stay" cases between them.
TRANSITION_TABLE = [
    # I -> III on |F_I| >= F_delta (takes precedence over d <= 0).
    (STAGE_I, 1.0, F_DELTA, STAGE_III),
    (STAGE_I, 1.0, -F_DELTA, STAGE_III),
    (STAGE_I, -1.0, 2.0, STAGE_III),
    # I -> II on d <= 0.
    (STAGE_I, 0.0, 0.0, STAGE_II),
    (STAGE_I, -0.3, 0.4 * F_DELTA, STAGE_II),
    # I stays for d > 0 and |F_I| < F_delta.
    (STAGE_I, 1e-9, 0.0, STAGE_I),
    (STAGE_I, 0.05, 0.99 * F_DELTA, STAGE_I),
    # II -> III on |F_I| >= F_delta.
    (STAGE_II, 1.0, F_DELTA, STAGE_III),
    (STAGE_II, -1.0, -3.0, STAGE_III),
    # II -> I on d >= d_delta.
    (STAGE_II, D_DELTA, 0.0, STAGE_I),
    (STAGE_II, 5.0, 0.4 * F_DELTA, STAGE_I),
    # II stays inside the hysteresis band.
    (STAGE_II, 0.0, 0.0, STAGE_II),
    (STAGE_II, 0.99 * D_DELTA, 0.0, STAGE_II),
    (STAGE_II, -1.0, 0.99 * F_DELTA, STAGE_II),
    # III -> II on |F_I| < F_delta / 2 and d < d_delta.
    (STAGE_III, 0.99 * D_DELTA, 0.49 * F_DELTA, STAGE_II),
    (STAGE_III, -1.0, 0.0, STAGE_II),
    # III -> I on |F_I| < F_delta / 2 and d >= d_delta.
    (STAGE_III, D_DELTA, 0.0, STAGE_I),
    (STAGE_III, 2.0, -0.49 * F_DELTA, STAGE_I),
    # III stays while |F_I| >= F_delta / 2 (release hysteresis).
    (STAGE_III, 2.0, 0.5 * F_DELTA, STAGE_III),
    (STAGE_III, 2.0, 0.99 * F_DELTA, STAGE_III),
    (STAGE_III, -1.0, -0.6 * F_DELTA, STAGE_III),
]


@pytest.mark.parametrize("stage, distance_m, force_N, expected", TRANSITION_TABLE)
def test_transition_table(stage, distance_m, force_N, expected):
    assert next_stage(stage, LONG_S, distance_m, force_N, PARAMS) == expected


def test_distance_hysteresis():
    # I -> II only at d <= 0; back to I only at d >= d_delta.
    stage = STAGE_I
    for distance_m, expected in [
        (0.05, STAGE_I),
        (0.0, STAGE_II),
        (0.05, STAGE_II),
        (0.099, STAGE_II),
        (-0.02, STAGE_II),
        (0.1, STAGE_I),
        (0.05, STAGE_I),
    ]:
        stage = next_stage(stage, LONG_S, distance_m, 0.0, PARAMS)
        assert stage == expected


def test_force_hysteresis():
    # Contact at |F_I| >= F_delta, release only below F_delta / 2.
    stage = STAGE_I
    for force_N, expected in [
        (0.49, STAGE_I),
        (0.5, STAGE_III),
        (0.3, STAGE_III),
        (0.25, STAGE_III),
        (0.24, STAGE_I),  # d = 1 m >= d_delta: released to free motion
    ]:
        stage = next_stage(stage, LONG_S, 1.0, force_N, PARAMS)
        assert stage == expected


@pytest.mark.parametrize(
    "stage, distance_m, force_N, relaxed",
    [
        (STAGE_II, 1.0, 0.0, STAGE_I),
        (STAGE_III, 0.0, 0.0, STAGE_II),
        (STAGE_III, 1.0, 0.0, STAGE_I),
    ],
)
def test_min_dwell_delays_less_conservative_transitions(stage, distance_m, force_N, relaxed):
    assert next_stage(stage, 0.0, distance_m, force_N, PARAMS) == stage
    assert next_stage(stage, 0.999 * DWELL, distance_m, force_N, PARAMS) == stage
    assert next_stage(stage, DWELL, distance_m, force_N, PARAMS) == relaxed


@pytest.mark.parametrize(
    "stage, distance_m, force_N, safer",
    [
        (STAGE_I, -0.1, 0.0, STAGE_II),
        (STAGE_I, 1.0, 1.0, STAGE_III),
        (STAGE_II, 0.0, 1.0, STAGE_III),
    ],
)
def test_safety_transitions_are_never_delayed(stage, distance_m, force_N, safer):
    assert next_stage(stage, 0.0, distance_m, force_N, PARAMS) == safer


BAD = [math.nan, math.inf, -math.inf]


@pytest.mark.parametrize("bad", BAD)
def test_non_finite_distance_is_collision_expected(bad):
    # Read as d = -inf (+inf too: a non-finite d is not trusted).
    assert next_stage(STAGE_I, LONG_S, bad, 0.0, PARAMS) == STAGE_II
    assert next_stage(STAGE_II, LONG_S, bad, 0.0, PARAMS) == STAGE_II
    # Contact released with a bad d: Stage II, never straight to Stage I.
    assert next_stage(STAGE_III, LONG_S, bad, 0.0, PARAMS) == STAGE_II


@pytest.mark.parametrize("bad", BAD)
def test_non_finite_force_is_contact(bad):
    for stage in (STAGE_I, STAGE_II, STAGE_III):
        assert next_stage(stage, LONG_S, 1.0, bad, PARAMS) == STAGE_III


def test_non_finite_dwell_time_holds_the_stage():
    # An unknown time in stage never relaxes the stage ...
    assert next_stage(STAGE_II, math.nan, 1.0, 0.0, PARAMS) == STAGE_II
    assert next_stage(STAGE_III, math.nan, 1.0, 0.0, PARAMS) == STAGE_III
    # ... and never delays a safety reaction.
    assert next_stage(STAGE_I, math.nan, -1.0, 0.0, PARAMS) == STAGE_II


def _run_fsm(distances_m, period_s, params=PARAMS):
    """Runs next_stage on a d sequence (F_I = 0); returns the switch times (s)."""
    stage = STAGE_I
    entry_s = 0.0
    switch_times_s = []
    for k, distance_m in enumerate(distances_m):
        time_s = k * period_s
        new_stage = next_stage(stage, time_s - entry_s, distance_m, 0.0, params)
        if new_stage != stage:
            switch_times_s.append(time_s)
            stage, entry_s = new_stage, time_s
    return switch_times_s


def test_no_chattering_on_noisy_distance():
    # d = 0.02 sin(2 pi 0.5 t) + N(0, 0.01) m at 1 kHz for 10 s: it hovers
    # around 0 and crosses it hundreds of times, but its peak
    # (0.02 + 4.5 sigma ~ 0.065 m) stays below d_delta = 0.1 m, so the
    # hysteresis admits exactly one switch: I -> II at the first d <= 0.
    period_s = 1e-3
    rng = np.random.default_rng(20240)
    t = np.arange(10_000) * period_s
    distances_m = 0.02 * np.sin(2.0 * np.pi * 0.5 * t) + rng.normal(0.0, 0.01, t.size)
    zero_crossings = int(np.sum(np.diff(np.sign(distances_m)) != 0))
    assert zero_crossings > 100  # the input really chatters around 0
    switch_times_s = _run_fsm(distances_m.tolist(), period_s)
    assert len(switch_times_s) == 1
    assert switch_times_s[0] == pytest.approx(period_s * int(np.argmax(distances_m <= 0.0)))


def test_noise_across_the_whole_band_respects_the_dwell():
    # A harsher input whose noise crosses both thresholds: 0.05 + N(0, 0.05) m.
    # Every switch back to Stage I (the less conservative direction) comes
    # at least min_dwell after the switch before it, and there are far fewer
    # switches than ticks. Safety switches (I -> II) are not delayed, so an
    # I -> II may follow an II -> I by one tick (see fsm.py); the issue's
    # "no two switches within 50 ms" needs noise below the d_delta band, as
    # in test_no_chattering_on_noisy_distance.
    period_s = 1e-3
    rng = np.random.default_rng(7)
    distances_m = (0.05 + rng.normal(0.0, 0.05, 10_000)).tolist()
    switch_times_s = _run_fsm(distances_m, period_s)
    back_to_free = switch_times_s[1::2]  # switches alternate I->II, II->I
    entered_ii = switch_times_s[0::2]
    for entry_s, leave_s in zip(entered_ii, back_to_free, strict=False):
        assert leave_s - entry_s >= DWELL - 1e-12
    # With a 50 ms dwell there can be at most 2 switches per 51 ms.
    assert len(switch_times_s) <= 2 * (10.0 / (DWELL + period_s)) + 2


def test_immediate_safety_switch_after_release():
    # Documents the behaviour behind the previous test's caveat: after
    # II -> I, a d <= 0 on the next tick re-enters Stage II at once.
    distances_m = [-0.01] * 60 + [0.2] + [-0.01] * 5
    switch_times_s = _run_fsm(distances_m, 1e-3)
    assert switch_times_s[:3] == pytest.approx([0.0, 0.06, 0.061])


@pytest.mark.parametrize(
    "field, value",
    [
        ("distance_margin_m", 0.0),
        ("distance_margin_m", -0.1),
        ("force_margin_N", 0.0),
        ("min_dwell_s", -1e-3),
        ("distance_margin_m", math.nan),
        ("force_margin_N", math.inf),
        ("min_dwell_s", math.nan),
    ],
)
def test_switching_params_validation(field, value):
    with pytest.raises(ValueError, match=field):
        StageSwitchingParams(**{field: value})


def _run_memory_fsm(samples, params=PARAMS, period_s=1e-3):
    """Runs step_fsm on (d, F_I, clear) per tick; returns the stage sequence."""
    state = FsmState()
    stages = [state.stage]
    for k, (distance_m, force_N, clear) in enumerate(samples):
        state = step_fsm(state, k * period_s, distance_m, force_N, params, obstacle_clear=clear)
        stages.append(state.stage)
    return stages, state


def _cycles(stages):
    compact = [s for i, s in enumerate(stages) if i == 0 or s != stages[i - 1]]
    return sum(
        1
        for a, b, c in zip(compact, compact[1:], compact[2:], strict=False)
        if (a, b, c) == (1, 2, 1)
    )


#: The first reading of Remark 8's memory: no second return until the approach ends.
HOLD_TO_THE_END = StageSwitchingParams(repeat_hold_s=1e6)


def _flicker(ticks, block=100):
    """100 ms blocks alternating "stale" (d = -1) and "fresh, room" (d = 1),
    the obstacle perceived all the time (not clear): one approach."""
    return [((-1.0 if (k // block) % 2 == 0 else 1.0), 0.0, False) for k in range(ticks)]


def test_one_cycle_per_approach_when_the_hold_lasts_the_approach():
    """Remark 8: a flickering d gives one I -> II -> I cycle, then II holds."""
    stages, state = _run_memory_fsm(_flicker(2000), HOLD_TO_THE_END)
    assert _cycles(stages) == 1
    assert stages[-1] == STAGE_II
    assert state.returns_this_approach == 1


def _stage_runs(stages, period_s=1e-3):
    """[(stage, duration in s)] of consecutive equal stages."""
    runs, start = [], 0
    for k in range(1, len(stages) + 1):
        if k == len(stages) or stages[k] != stages[start]:
            runs.append((stages[start], (k - start) * period_s))
            start = k
    return runs


def test_a_later_return_within_one_approach_waits_the_repeat_hold():
    """The default: one cycle per repeat_hold_s, never the 100 ms flicker."""
    params = StageSwitchingParams(repeat_hold_s=0.5)
    stages, _ = _run_memory_fsm(_flicker(4000), params)
    runs = _stage_runs(stages)
    stage2 = [duration for stage, duration in runs if stage == STAGE_II]
    # The first return waits for the first fresh block only (100 ms), every
    # later one the hold: Stage II is entered at a stale block and left on the
    # first fresh tick 0.5 s later (blocks start on whole 100 ms).
    assert stage2[0] == pytest.approx(0.1, abs=2e-3)
    for duration in stage2[1:-1]:
        assert duration == pytest.approx(params.repeat_hold_s, abs=2e-3)
    # 4 s: the first cycle by 0.2 s, then one per 0.6 s (0.5 s II + 0.1 s I).
    assert _cycles(stages) == 1 + int((4.0 - 0.2) / 0.6)
    # Without the hold the same flicker cycles every 200 ms.
    no_hold = StageSwitchingParams(repeat_hold_s=PARAMS.min_dwell_s)
    assert _cycles(_run_memory_fsm(_flicker(4000), no_hold)[0]) >= 19


def test_the_repeat_hold_is_validated_by_name():
    for value in (0.01, math.nan, 2e6):  # below the 50 ms dwell, not a number, too long
        with pytest.raises(ValueError, match="repeat_hold_s"):
            StageSwitchingParams(repeat_hold_s=value)


def test_a_clear_obstacle_or_a_contact_starts_a_new_approach():
    flicker = _flicker(400)
    clear = [(1.0, 0.0, True)] * 100
    stages, _ = _run_memory_fsm(flicker + clear + flicker, HOLD_TO_THE_END)
    compact = [s for i, s in enumerate(stages) if i == 0 or s != stages[i - 1]]
    # Approach 1: one cycle, then II holds until the obstacle is seen clear
    # (that ends the approach and releases II); approach 2: one cycle, II holds.
    assert compact == [1, 2, 1, 2, 1, 2, 1, 2]
    assert stages[400] == STAGE_II and stages[401] == STAGE_I
    contact = [(-1.0, 2.0, False)] * 100 + [(-1.0, 0.0, False)] * 100
    stages, state = _run_memory_fsm(flicker + contact + [(1.0, 0.0, False)] * 100, HOLD_TO_THE_END)
    # The return after the contact is that approach's one return.
    assert stages[-1] == STAGE_I
    assert state.returns_this_approach == 1


def test_step_fsm_matches_next_stage_without_flicker():
    """On a clean approach the memory changes nothing (I -> II -> III -> II -> I)."""
    samples = (
        [(1.0, 0.0, True)] * 50
        + [(-0.5, 0.0, False)] * 100
        + [(-0.5, 3.0, False)] * 100
        + [(-0.5, 0.0, False)] * 100
        + [(1.0, 0.0, False)] * 100
    )
    stages, state = _run_memory_fsm(samples)
    compact = [s for i, s in enumerate(stages) if i == 0 or s != stages[i - 1]]
    assert compact == [1, 2, 3, 2, 1]
    assert state.num_switches == 4


@pytest.mark.parametrize("bad_stage", [0, 7, -3])
def test_step_fsm_reads_a_corrupted_stage_as_contact(bad_stage):
    state = FsmState(stage=bad_stage)
    new = step_fsm(state, 1.0, 1.0, 5.0, PARAMS, obstacle_clear=False)
    assert new.stage == STAGE_III


def _run_with_distances(samples, params=HOLD_TO_THE_END, period_s=1e-3):
    """step_fsm on (d, fresh dbar or inf) per tick, never clear, no force."""
    state = FsmState()
    stages = [state.stage]
    for k, (distance_m, fresh_m) in enumerate(samples):
        state = step_fsm(
            state,
            k * period_s,
            distance_m,
            0.0,
            params,
            obstacle_clear=False,
            fresh_distance_m=fresh_m,
        )
        stages.append(state.stage)
    return stages, state


def _second_entry(fresh_after):
    """One cycle (II 100 ms, I 100 ms), then a second Stage II entry (d < 0) and
    400 ms of d = 1 with the fresh dbar ``fresh_after(k)``; the dbar was 0.05 m
    until then."""
    first = [(-1.0, 0.05)] * 100 + [(1.0, 0.05)] * 100 + [(-1.0, 0.05)] * 50
    return first + [(1.0, fresh_after(k)) for k in range(400)]


def test_a_receding_obstacle_ends_the_approach():
    """A fresh dbar d_delta above the approach's least one: the hold is released."""
    margin_m = HOLD_TO_THE_END.distance_margin_m
    stages, state = _run_with_distances(_second_entry(lambda k: 0.05 + margin_m + 1e-3))
    assert _cycles(stages) == 2
    assert stages[-1] == STAGE_I
    # Released once the dwell is over (50 ms after the entry at tick 200, and
    # a tick of float rounding).
    assert stages[252] == STAGE_I
    assert state.closest_distance_m == pytest.approx(0.05 + margin_m + 1e-3)


@pytest.mark.parametrize(
    "fresh_after",
    [
        lambda k: 0.05 + 0.9 * HOLD_TO_THE_END.distance_margin_m,  # hovers within d_delta
        lambda k: math.inf,  # stale or missing: no fresh reading
        lambda k: math.nan,  # a corrupt reading
        lambda k: -math.inf if k % 2 else 10.0,  # -inf never becomes the least distance
    ],
    ids=["hovering", "stale", "nan", "minus_inf"],
)
def test_hovering_or_stale_readings_keep_the_hold(fresh_after):
    stages, state = _run_with_distances(_second_entry(fresh_after))
    if fresh_after(0) == 10.0:
        # 10 m is d_delta above the least distance 0.05 m: a real recession;
        # -inf on the other ticks must not have lowered the least distance.
        assert state.closest_distance_m == 10.0
        return
    assert _cycles(stages) == 1
    assert stages[-1] == STAGE_II
    assert state.returns_this_approach == 1
