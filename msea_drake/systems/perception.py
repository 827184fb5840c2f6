"""PerceptionEstimator: the held 3-sigma range estimate of eq. (11) as a LeafSystem."""

import math

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from msea_drake.core.estimator import (
    EstimatorParams,
    empty_window,
    estimate_at_time,
    push_to_window,
    window_from_vector,
    window_to_vector,
)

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


class PerceptionEstimator(LeafSystem):
    """Samples a range sensor every T_s and holds the eq. (11) estimate.

    The window of the last ``window_size`` valid samples lives in the
    Context's discrete state, so a Context fully describes a run. Samples are
    taken at initialization and then periodically at T_s (sample-and-hold:
    the outputs change only at multiples of T_s, except ``sample_age_s``).

    Input ports:
        range_m: raw range reading (m); NaN or +-inf are handled by the
            estimator's sample policy.
        range_valid: 1.0 for a valid sample, 0.0 for a dropped one.

    Output ports:
        distance_estimate_m: held d_S (m), 0.0 (fail-safe) without fresh data.
        closing_speed_m_per_s: held closing speed (m/s), positive when the
            gap shrinks.
        sigma_m: the sigma used in eq. (11) (m).
        num_samples: samples behind the estimate (0: fail-safe).
        sample_age_s: time since the newest accepted sample (s);
            ``NO_SAMPLE_AGE_S`` before the first one.
        estimate: the held state [d_S, closing speed, sigma, num_samples,
            newest sample time (s)] as one vector (``ESTIMATE_FIELDS``), for
            loggers and the StageFsm; a state output port.
    """

    def __init__(self, params: EstimatorParams = EstimatorParams()):
        super().__init__()
        if not isinstance(params, EstimatorParams):
            raise ValueError(f"params = {params!r} is not allowed: it must be an EstimatorParams")
        self._params = params
        self._range_port = self.DeclareVectorInputPort("range_m", 1)
        self._valid_port = self.DeclareVectorInputPort("range_valid", 1)
        times, ranges, count = empty_window(params.window_size)
        self._window_index = self.DeclareDiscreteState(
            BasicVector(np.array(window_to_vector(times, ranges, count)))
        )
        # [d_S, closing speed, sigma, num_samples, newest sample time]
        self._held_index = self.DeclareDiscreteState(
            BasicVector(np.array([0.0, 0.0, 0.0, 0.0, -NO_SAMPLE_AGE_S]))
        )
        self.DeclareInitializationDiscreteUpdateEvent(self._sample)
        self.DeclarePeriodicDiscreteUpdateEvent(params.sample_period_s, 0.0, self._sample)
        held_ticket = {self.discrete_state_ticket(self._held_index)}
        for offset, name in enumerate(ESTIMATE_FIELDS[:4]):
            self.DeclareVectorOutputPort(
                name,
                1,
                lambda context, output, i=offset: output.SetAtIndex(0, self._held(context)[i]),
                prerequisites_of_calc=held_ticket,
            )
        age_tickets = held_ticket | {self.time_ticket()}
        self.DeclareVectorOutputPort(
            "sample_age_s",
            1,
            lambda context, output: output.SetAtIndex(0, self._age_s(context)),
            prerequisites_of_calc=age_tickets,
        )
        self.DeclareStateOutputPort("estimate", self._held_index)

    @property
    def params(self) -> EstimatorParams:
        """The estimator parameters."""
        return self._params

    def _held(self, context) -> np.ndarray:
        return context.get_discrete_state(self._held_index).get_value()

    def _age_s(self, context) -> float:
        held = self._held(context)
        if held[3] < 0.5:
            return NO_SAMPLE_AGE_S
        return context.get_time() - held[4]

    def _sample(self, context, discrete_state):
        params = self._params
        now_s = context.get_time()
        range_m = float(self._range_port.Eval(context)[0])
        valid = float(self._valid_port.Eval(context)[0]) > 0.5
        times, ranges, count = window_from_vector(
            context.get_discrete_state(self._window_index).get_value(),
            params.window_size,
        )
        times, ranges, count = push_to_window(
            times, ranges, count, now_s, range_m, params, valid=valid
        )
        estimate = estimate_at_time(times, ranges, count, now_s, params)
        newest_s = times[-1] if count > 0 else -NO_SAMPLE_AGE_S
        discrete_state.set_value(self._window_index, window_to_vector(times, ranges, count))
        discrete_state.set_value(
            self._held_index,
            [
                estimate.distance_m,
                estimate.closing_speed_m_per_s,
                estimate.sigma_m,
                float(estimate.num_samples),
                newest_s if math.isfinite(newest_s) else -NO_SAMPLE_AGE_S,
            ],
        )
        return EventStatus.Succeeded()
