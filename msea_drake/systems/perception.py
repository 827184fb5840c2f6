"""PerceptionEstimator: the held 3-sigma range estimate of eq. (11) as a LeafSystem."""

import math

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from msea_drake.core.estimator import (
    FAIL_SAFE_ESTIMATE,
    EstimatorParams,
    empty_window,
    estimate_at_time,
    estimate_from_window,
    push_to_window,
    window_from_vector,
    window_to_vector,
)
from msea_drake.core.validation import require_in_range, require_int_at_least

#: Reported sample age (s) before any sample was received: finite, and far
#: beyond any staleness limit.
NO_SAMPLE_AGE_S = 1e9

#: Layout of the ``estimate`` output port (the held state: reading it costs
#: no Python call). The age of the estimate is now - newest_sample_time_s.
ESTIMATE_FIELDS = (
    "distance_estimate_m",
    "closing_speed_m_per_s",
    "sigma_m",
    "num_samples",
    "newest_sample_time_s",
)
#: Floats per obstacle in the ``estimate`` port.
ESTIMATE_SIZE = len(ESTIMATE_FIELDS)


class PerceptionEstimator(LeafSystem):
    """Samples N range readings every T_s and holds the eq. (11) estimates.

    One window of the last ``window_size`` valid samples per obstacle lives in
    the Context's discrete state, so a Context fully describes a run. Samples
    are taken at initialization and then periodically at T_s
    (sample-and-hold: the outputs change only at multiples of T_s, except
    ``sample_age_s``).

    Measurements out of range (the safe side, issue 25): a reading marked
    valid that is NaN, or below ``min_range_m`` (finite), is not a distance
    the sensor can measure. It is not pushed into the window (a glitch must
    not bend the line fit), the obstacle's held estimate for that sensor
    period is the fail-safe one (distance 0, no samples: the obstacle may be
    adjacent, so eq. (7) gives d < 0 and the FSM brakes in Stage II), and it
    is flagged on ``measurement_out_of_range`` and counted in
    ``num_measurements_out_of_range``. The next valid reading resumes the
    estimate from the window. A reading between ``min_range_m`` and 0 is a
    signed gap in contact (the simulated sensor reads minus the penetration:
    down to -0.26 m for IC on the paper's 100 N/m obstacle), stored as 0.0
    (adjacent) by the estimator's sample policy; +inf and -inf are the
    "no return" and "too close" codes of ROS REP 117 (capped, 0.0); a
    dropped sample (``range_valid`` 0) is a missing reading. None of these
    is flagged.

    Input ports:
        range_m: raw range reading per obstacle (m, size N); NaN or +-inf are
            handled by the estimator's sample policy.
        range_valid: per obstacle 1.0 for a valid sample, 0.0 for a dropped
            one (size N).

    Output ports (size N each, obstacle i at index i):
        distance_estimate_m: held d_S (m). 0.0 (fail-safe) without data;
            when the newest sample is stale, the window's last estimate
            while ``params.unseen_human_speed_m_per_s`` is set (the metric
            reads it by its age: ``msea_drake.core.estimator``,
            ``unseen_distance_m``), else 0.0.
        closing_speed_m_per_s: held closing speed (m/s), positive when the
            gap shrinks.
        sigma_m: the sigma used in eq. (11) (m).
        num_samples: samples behind the estimate (0: fail-safe).
        sample_age_s: time since the newest accepted sample (s);
            ``NO_SAMPLE_AGE_S`` before the first one.
        estimate: the held state, N rows of ``ESTIMATE_FIELDS`` [d_S, closing
            speed, sigma, num_samples, newest sample time (s)] (size 5 N),
            for loggers and the StageFsm; a state output port.
        measurement_out_of_range: per obstacle 1.0 when the last sample's
            reading was out of range (see above), else 0.0 (size N; a state
            output port, held like the estimate).
        num_measurements_out_of_range: readings out of range so far, over
            all obstacles (a state output port).

    Args:
        params: the estimator's parameters.
        num_obstacles: N, the range channels.
        min_range_m: the lowest reading the sensor can report (m), finite and
            <= 0; None (default): -d_P (``params.perception_range_m``), the
            depth below which eq. (7) already reads a distance as no closer
            than "adjacent" (``msea_drake.core.metric``).
    """

    def __init__(
        self,
        params: EstimatorParams = EstimatorParams(),
        num_obstacles: int = 1,
        *,
        min_range_m: float | None = None,
    ):
        super().__init__()
        if not isinstance(params, EstimatorParams):
            raise ValueError(f"params = {params!r} is not allowed: it must be an EstimatorParams")
        self._num_obstacles = require_int_at_least("num_obstacles", num_obstacles, 1)
        if min_range_m is None:
            min_range_m = -params.perception_range_m
        self._min_range_m = require_in_range("min_range_m", min_range_m, -math.inf, 0.0)
        self._params = params
        count = self._num_obstacles
        self._range_port = self.DeclareVectorInputPort("range_m", count)
        self._valid_port = self.DeclareVectorInputPort("range_valid", count)
        times, ranges, samples = empty_window(params.window_size)
        empty = window_to_vector(times, ranges, samples)
        self._window_size = len(empty)
        self._window_index = self.DeclareDiscreteState(BasicVector(np.array(empty * count)))
        held = [0.0, 0.0, 0.0, 0.0, -NO_SAMPLE_AGE_S] * count
        self._held_index = self.DeclareDiscreteState(BasicVector(np.array(held)))
        # The initialization sample is taken again by the periodic event at
        # t = 0: only the periodic one counts a reading out of range.
        self.DeclareInitializationDiscreteUpdateEvent(
            lambda context, discrete_state: self._sample(context, discrete_state, False)
        )
        self.DeclarePeriodicDiscreteUpdateEvent(params.sample_period_s, 0.0, self._sample)
        held_ticket = {self.discrete_state_ticket(self._held_index)}
        for offset, name in enumerate(ESTIMATE_FIELDS[:4]):
            self.DeclareVectorOutputPort(
                name,
                count,
                lambda context, output, i=offset: output.SetFromVector(
                    self._held(context)[i::ESTIMATE_SIZE]
                ),
                prerequisites_of_calc=held_ticket,
            )
        self.DeclareVectorOutputPort(
            "sample_age_s",
            count,
            lambda context, output: output.SetFromVector(self._age_s(context)),
            prerequisites_of_calc=held_ticket | {self.time_ticket()},
        )
        self.DeclareStateOutputPort("estimate", self._held_index)
        self._out_of_range_index = self.DeclareDiscreteState(count)
        self.DeclareStateOutputPort("measurement_out_of_range", self._out_of_range_index)
        self._out_of_range_count_index = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("num_measurements_out_of_range", self._out_of_range_count_index)

    @property
    def params(self) -> EstimatorParams:
        """The estimator parameters."""
        return self._params

    @property
    def num_obstacles(self) -> int:
        """N, the number of range channels."""
        return self._num_obstacles

    @property
    def min_range_m(self) -> float:
        """The lowest reading the sensor can report (m)."""
        return self._min_range_m

    def num_measurements_out_of_range(self, root_context) -> int:
        """Readings out of range in a Context (as of its last sample).

        Args:
            root_context: the diagram's Context (or this system's own).
        """
        context = self.GetMyContextFromRoot(root_context)
        return round(context.get_discrete_state(self._out_of_range_count_index).GetAtIndex(0))

    def _held(self, context) -> np.ndarray:
        return context.get_discrete_state(self._held_index).get_value()

    def _age_s(self, context) -> np.ndarray:
        held = self._held(context)
        ages = context.get_time() - held[4::ESTIMATE_SIZE]
        ages[held[3::ESTIMATE_SIZE] < 0.5] = NO_SAMPLE_AGE_S
        return ages

    def _sample(self, context, discrete_state, count_faults: bool = True):
        params = self._params
        now_s = context.get_time()
        ranges_m = self._range_port.Eval(context).tolist()
        valid = self._valid_port.Eval(context).tolist()
        windows = context.get_discrete_state(self._window_index).get_value().tolist()
        size = self._window_size
        min_range_m = self._min_range_m
        hold_stale = params.unseen_human_speed_m_per_s is not None
        new_windows = []
        held = []
        flags = []
        for i in range(self._num_obstacles):
            times, ranges, count = window_from_vector(
                windows[i * size : (i + 1) * size], params.window_size
            )
            range_m = ranges_m[i]
            is_valid = valid[i] > 0.5
            # Out of range (class doc): NaN, or below min_range_m but not
            # the -inf code.
            out_of_range = is_valid and (range_m != range_m or -math.inf < range_m < min_range_m)
            flags.append(1.0 if out_of_range else 0.0)
            if out_of_range:
                estimate = FAIL_SAFE_ESTIMATE  # the window keeps its samples
            else:
                times, ranges, count = push_to_window(
                    times, ranges, count, now_s, range_m, params, valid=is_valid
                )
                estimate = estimate_at_time(times, ranges, count, now_s, params)
                if count > 0 and estimate.num_samples == 0 and hold_stale:
                    # Stale: hold the window's last estimate; eq. (7) reads
                    # it by its age (core.estimator.unseen_distance_m).
                    estimate = estimate_from_window(times, ranges, count, params)
            newest_s = times[-1] if count > 0 else -NO_SAMPLE_AGE_S
            new_windows.extend(window_to_vector(times, ranges, count))
            held.extend(
                (
                    estimate.distance_m,
                    estimate.closing_speed_m_per_s,
                    estimate.sigma_m,
                    float(estimate.num_samples),
                    newest_s if math.isfinite(newest_s) else -NO_SAMPLE_AGE_S,
                )
            )
        discrete_state.set_value(self._window_index, np.array(new_windows))
        discrete_state.set_value(self._held_index, np.array(held))
        discrete_state.set_value(self._out_of_range_index, np.array(flags))
        faults = sum(flags)
        if faults and count_faults:
            count = context.get_discrete_state(self._out_of_range_count_index).GetAtIndex(0)
            discrete_state.set_value(self._out_of_range_count_index, np.array((count + faults,)))
        return EventStatus.Succeeded()
