"""TimeScaledReference: the arm's TCP reference replayed at the SSM-allowed path rate.

SSM on the arm (docs/arm.md, "SSM on the arm") slows the TCP along its
Cartesian reference instead of governing one axis: the reference
p_ref(sigma) = c + a sin(w sigma + phi) (the scenario's
:class:`~msea_drake.scenes.arm.scenario.CartesianReference`) is evaluated at
a path time sigma whose rate r = dsigma/dt in [0, 1] is chosen every tick by
:class:`msea_drake.core.ssm.PathTimeScaling`, so that the reference's speed
towards the human, r (u . dp_ref/dsigma), stays at or below the speed at
which ISO/TS 15066's S_p equals the separation. The output is the reference
to track, [p_ref(sigma), r dp_ref/dsigma(sigma)], in place of the C++
``Sine`` source of the other controllers; with r = 1 throughout, sigma = t
at every tick and the two agree.

S_p must hold for every part of the person, not only for the critical one
the law along u acts on (measured: with the critical obstacle alone, the
TCP slid along the touched hand towards the forearm at 0.19 m/s with 3.6 cm
to spare where S_p asked for 4.3 cm), so the rate is the smallest over the
obstacles. Per tick it reads, for each obstacle i, from the previous tick
(all state outputs upstream, so there is no algebraic loop): the
PerceptionEstimator's estimate (D_i = min(d_S,i, d_P) and the closing speed,
read as eq. (7) reads them: a stale or missing estimate is D_i = 0), the
held contact axes u_i (the ArmTaskController's ``next_axis_state`` through
its ZeroOrderHold: the last trusted normal, never the NaN of an exact touch)
and the contact axes' rows (the robot's speed along u_i). Its output depends
on its state only.

Faults: a non-finite D_i gives v_allowed = 0; a non-finite closing or robot
speed the ISO 13855 human speed (2 m/s); a non-finite or zero axis u_i takes
the reference's whole speed |dp_ref/dsigma| as its speed towards the human
(the direction is unknown: the safe side).
"""

import math

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from msea_drake.core.axis import AXIS_FIELDS, AXIS_SIZE
from msea_drake.core.estimator import EstimatorParams, unseen_distance_m
from msea_drake.core.ssm import PathTimeScaling, PathTimeScalingState
from msea_drake.core.validation import require_int_at_least
from msea_drake.systems.perception import ESTIMATE_FIELDS, ESTIMATE_SIZE

#: Layout of the ``time_scaling`` output (``PathTimeScalingState``).
TIME_SCALING_FIELDS = PathTimeScalingState._fields
_DISTANCE = ESTIMATE_FIELDS.index("distance_estimate_m")
_CLOSING = ESTIMATE_FIELDS.index("closing_speed_m_per_s")
_SAMPLES = ESTIMATE_FIELDS.index("num_samples")
_NEWEST = ESTIMATE_FIELDS.index("newest_sample_time_s")
_VELOCITY = AXIS_FIELDS.index("velocity_m_per_s")
_SUCCEEDED = EventStatus.Succeeded()


class TimeScaledReference(LeafSystem):
    """[p_ref(sigma), r dp_ref/dsigma] with sigma advanced at the SSM rate (module doc).

    Input ports:
        perception: the PerceptionEstimator's ``estimate`` (N rows of
            ``ESTIMATE_FIELDS``).
        axis_state: [s_i (N), u_i (3 N)], the held contact axes.
        contact_axes: N rows of ``AXIS_FIELDS`` (the robot's speed along u_i).

    Output ports:
        reference: [p_ref (m), dp_ref/dt (m/s)] (6), world.
        time_scaling: ``TIME_SCALING_FIELDS`` of the last tick (sigma, r,
            v_allowed, v_h).
    """

    def __init__(
        self,
        reference,
        time_scaling: PathTimeScaling,
        estimator: EstimatorParams,
        num_obstacles: int,
    ):
        """Builds the system.

        Args:
            reference: the nominal reference (``position_m(t)`` and
                ``velocity_m_per_s(t)``, e.g. a ``CartesianReference``).
            time_scaling: the law (its ``params.control_period_s`` is the tick).
            estimator: d_P and the staleness limit of the estimates.
            num_obstacles: N >= 1.
        """
        super().__init__()
        if not isinstance(estimator, EstimatorParams):
            raise ValueError(
                f"estimator = {estimator!r} is not allowed: it must be an EstimatorParams"
            )
        self._range_m = estimator.perception_range_m
        self._max_age_s = estimator.max_sample_age_s
        self._estimator = estimator
        if not isinstance(time_scaling, PathTimeScaling):
            raise ValueError(
                f"time_scaling = {time_scaling!r} is not allowed: it must be a PathTimeScaling"
            )
        for attribute in ("position_m", "velocity_m_per_s"):
            if not callable(getattr(reference, attribute, None)):
                raise ValueError(
                    f"reference = {reference!r} is not allowed: it must have {attribute}(t)"
                )
        self._count = require_int_at_least("num_obstacles", num_obstacles, 1)
        self._reference = reference
        self._law = time_scaling
        period_s = time_scaling.params.control_period_s
        self._perception_port = self.DeclareVectorInputPort(
            "perception", ESTIMATE_SIZE * self._count
        )
        self._axis_state_port = self.DeclareVectorInputPort("axis_state", 4 * self._count)
        self._axes_port = self.DeclareVectorInputPort("contact_axes", AXIS_SIZE * self._count)
        self._state_index = self.DeclareDiscreteState(
            BasicVector(np.array(time_scaling.initial_state(), dtype=float))
        )
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "reference",
            6,
            self._calc_reference,
            prerequisites_of_calc={self.discrete_state_ticket(self._state_index)},
        )
        self.DeclareStateOutputPort("time_scaling", self._state_index)

    def _calc_reference(self, context, output):
        path_time_s, rate, *_ = context.get_discrete_state(self._state_index).get_value().tolist()
        position = self._reference.position_m(path_time_s)
        velocity = rate * np.asarray(self._reference.velocity_m_per_s(path_time_s))
        output.SetFromVector(np.concatenate((position, velocity)))

    def _update(self, context, discrete_state):
        state = PathTimeScalingState._make(
            context.get_discrete_state(self._state_index).get_value().tolist()
        )
        count = self._count
        estimates = self._perception_port.Eval(context).tolist()
        held = self._axis_state_port.Eval(context).tolist()
        axes = self._axes_port.Eval(context).tolist()
        path_velocity = self._reference.velocity_m_per_s(state.path_time_s).tolist()
        path_speed = math.sqrt(sum(c * c for c in path_velocity))
        now_s = context.get_time()
        obstacles = []
        for i in range(count):
            e = ESTIMATE_SIZE * i
            distance = estimates[e + _DISTANCE]
            samples = estimates[e + _SAMPLES]
            fresh = (
                samples >= 1
                and samples != math.inf
                and now_s - estimates[e + _NEWEST] <= self._max_age_s
                and math.isfinite(distance)
            )
            robot_speed = axes[AXIS_SIZE * i + _VELOCITY]
            # As eq. (7) reads the estimate: missing is adjacent, stale is
            # the last estimate less what the gap can have closed since.
            if fresh:
                separation = min(distance, self._range_m)
            else:
                separation = unseen_distance_m(
                    distance, samples, now_s - estimates[e + _NEWEST], robot_speed, self._estimator
                )
            closing = estimates[e + _CLOSING]
            if not (fresh and samples >= 2 and distance < self._range_m):
                closing = robot_speed  # no speed estimate (Remark 4): v_h = 0
            u = held[count + 3 * i : count + 3 * i + 3]
            norm = math.sqrt(sum(c * c for c in u))
            if math.isfinite(norm) and norm > 0.5:
                toward = sum(u[j] * path_velocity[j] for j in range(3)) / norm
            else:
                toward = path_speed
            obstacles.append((separation, closing, robot_speed, toward))
        new = self._law.step(state, obstacles)
        discrete_state.set_value(self._state_index, np.array(new, dtype=float))
        return _SUCCEEDED
