"""StageFsm: the safety metric of eq. (7) and the stage FSM of Remark 8."""

import dataclasses
import math

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from msea_drake.core.axis import AXIS_FIELDS, AXIS_SIZE
from msea_drake.core.fsm import FsmState, Stage, StageSwitchingParams, step_fsm
from msea_drake.core.metric import (
    SafetyMetric,
    SafetyMetricParams,
    critical_metric_constants,
    critical_safety_metric,
    safety_metric,
)
from msea_drake.core.validation import require_int_at_least, require_positive
from msea_drake.systems.perception import ESTIMATE_FIELDS, ESTIMATE_SIZE

#: Layout of the ``safety_metric`` output port (SafetyMetric field order).
METRIC_FIELDS = SafetyMetric._fields
#: Layout of the ``decision`` output port: the stage, the index of the
#: critical obstacle, then the metric of that obstacle.
DECISION_FIELDS = ("stage", "critical_obstacle", *METRIC_FIELDS)
_METRIC_OFFSET = 2
_AXIS_MASS = AXIS_FIELDS.index("effective_mass_kg")
_AXIS_FORCE = AXIS_FIELDS.index("max_force_N")
_AXIS_VELOCITY = AXIS_FIELDS.index("velocity_m_per_s")
_ESTIMATE_AGE_BASE = ESTIMATE_FIELDS.index("newest_sample_time_s")
# Where num_switches is in the bookkeeping state (the FsmState's layout).
_SWITCHES = FsmState._fields.index("num_switches")
# The FsmState of a tick built by tuple.__new__ (C): the NamedTuple's
# generated constructor is one more Python frame.
_new_tuple = tuple.__new__
_AT_CONTACT = int(Stage.AT_CONTACT)
# Built once: constructing an EventStatus costs a pybind call per tick.
_SUCCEEDED = EventStatus.Succeeded()

#: The force sensor's range (N) a StageFsm assumes unless told otherwise: a
#: |F_I| above it (or a non-finite one) is a measurement out of range. 10 kN
#: is far above any contact force of the shipped scenes (the paper's IC peak
#: is 25 N; the largest transient limit of msea_drake.core.iso15066 is 420 N,
#: on the back and shoulders) and within the range of common 6-axis
#: force-torque sensors.
DEFAULT_MAX_INTERACTION_FORCE_N = 1.0e4


class StageFsm(LeafSystem):
    """Evaluates eq. (7) per obstacle every control period and switches stages.

    Every tick, for each of the N obstacles, eq. (7) is evaluated (with that
    obstacle's bubble model, ``metric_params``) along that
    obstacle's contact axis (its effective mass, force limit, approach
    velocity and acceleration: a_m = F_m,u / m_u, eq. 8); the obstacle with
    the smallest d is the critical one, and its d drives the transition table
    of Fig. 7 / Remark 8 (``msea_drake.core.fsm``).

    The outputs are state output ports (updated at each tick), so there is no
    direct feedthrough and no algebraic loop with the controller: the
    controller sees the stage decided at the previous tick (one control
    period of latency, as in a pipelined loop). All state is in the Context.

    Input ports:
        perception: PerceptionEstimator ``estimate`` (N rows of
            ``ESTIMATE_FIELDS``).
        contact_axes: N rows of ``AXIS_FIELDS`` (``msea_drake.core.axis``):
            the robot's state along each obstacle's contact axis.
        approach_acceleration_m_per_s2: the robot's acceleration along each
            axis (m/s^2, size N), used by d_R (Remark 3).
        interaction_force_N: the contact force on the robot (N; size
            ``interaction_force_size``): its Euclidean norm decides Stage
            III (for size 1 the sign is ignored).
        bubble_shape (only with ``bubble_shape_input``): per obstacle
            [C_r (1/m), phi (rad)], a perceived curvature and meeting angle
            for its eq. (10) (``msea_drake.perception``); a NaN entry keeps
            the obstacle's ``metric_params`` value.

    A measured force out of the sensor's range (|F_I| above
    ``max_interaction_force_N``, or not finite: issue 25) is flagged on
    ``measurement_out_of_range`` and counted in
    ``num_measurements_out_of_range``; its action is the conservative one of
    the transition table, contact (Stage III: E_SAFE, P_SAFE and the tank's
    gate bound what the robot may inject; a non-finite |F_I| never releases
    it). The tank's accounting never reads F_I (it books the controller's
    own work), so a glitch of the force cannot drain it.

    Output ports:
        decision: ``DECISION_FIELDS``: stage, critical obstacle index and its
            metric, as one vector (what the controller reads).
        stage: 1.0, 2.0 or 3.0 (``Stage``).
        critical_obstacle: index of the obstacle with the smallest d.
        safety_metric: ``METRIC_FIELDS`` of the critical obstacle (m, m/s,
            1.0/0.0 for perceived).
        safety_metric_m: d of eq. (7) (m) of the critical obstacle.
        available_distance_m: dbar - d_O (m), the room for Stage II braking.
        num_switches: stage switches so far.
        measurement_out_of_range: 1.0 while the ``interaction_force_N`` input
            is out of the sensor's range (see above), else 0.0 (evaluated
            from the input).
        num_measurements_out_of_range: ticks with the force out of range so
            far (a state output port).

    Args (besides the ports' data):
        max_interaction_force_N: the force sensor's range (N), finite and
            > 0 (default ``DEFAULT_MAX_INTERACTION_FORCE_N``).
    """

    def __init__(
        self,
        metric_params: SafetyMetricParams,
        switching: StageSwitchingParams,
        control_period_s: float,
        num_obstacles: int = 1,
        initial_stage: Stage = Stage.FREE_MOTION,
        interaction_force_size: int = 1,
        bubble_shape_input: bool = False,
        *,
        max_interaction_force_N: float = DEFAULT_MAX_INTERACTION_FORCE_N,
    ):
        super().__init__()
        self._max_interaction_force_N = require_positive(
            "max_interaction_force_N", max_interaction_force_N
        )
        self._num_obstacles = require_int_at_least("num_obstacles", num_obstacles, 1)
        force_size = require_int_at_least("interaction_force_size", interaction_force_size, 1)
        count = self._num_obstacles
        if isinstance(metric_params, SafetyMetricParams):
            metric_params = (metric_params,) * count
        if (
            not isinstance(metric_params, tuple | list)
            or len(metric_params) != count
            or not all(isinstance(params, SafetyMetricParams) for params in metric_params)
        ):
            raise ValueError(
                f"metric_params = {metric_params!r} is not allowed: it must be a "
                f"SafetyMetricParams or {count} of them (one per obstacle)"
            )
        metric_params = tuple(metric_params)
        if not isinstance(switching, StageSwitchingParams):
            raise ValueError(
                f"switching = {switching!r} is not allowed: it must be a StageSwitchingParams"
            )
        self._metric_params = metric_params
        #: Whether obstacles beyond d_P may skip eq. (7) (the same decisions;
        #: False evaluates every obstacle every tick). Only from 3 obstacles
        #: on: with 1 or 2 the plain loop is as fast (measured: 86 vs 88 us a
        #: tick on the hand and forearm, 183 vs 169 us on the 11-part person).
        self._shortcut = count > 2
        self._metric_constants = critical_metric_constants(metric_params)
        # Per obstacle [closing speed, d_O] of its last eq. (10) (not state:
        # a cache of a pure function, the same d_O either way).
        self._bubble_memos = [[(math.nan, math.nan)] for _ in range(count)]
        self._switching = switching
        require_positive("control_period_s", control_period_s)
        self._perception_port = self.DeclareVectorInputPort("perception", ESTIMATE_SIZE * count)
        self._axes_port = self.DeclareVectorInputPort("contact_axes", AXIS_SIZE * count)
        self._acceleration_port = self.DeclareVectorInputPort(
            "approach_acceleration_m_per_s2", count
        )
        # A vector force (an arm's, in world) needs no Python system for its
        # norm in front of the FSM: the norm is taken here.
        self._interaction_port = self.DeclareVectorInputPort("interaction_force_N", force_size)
        # Perceived shape inputs of eq. (10): the params are rebuilt when they
        # change (once per camera frame), a cache of a pure function of the
        # input, like the bubble memos.
        self._shape_port = (
            self.DeclareVectorInputPort("bubble_shape", 2 * count) if bubble_shape_input else None
        )
        self._base_metric_params = metric_params
        self._shape_applied = None
        # State (all discrete, updated together once per tick): the decision
        # [stage, critical index, metric of the last tick] and the bookkeeping
        # [stage, stage entry time (s), number of switches, II -> I returns in
        # this approach (Remark 8: at most one I -> II -> I cycle per
        # approach), the approach's least fresh distance (m)], i.e. the
        # FsmState. The stage is in both: a tick reads
        # the FsmState from one group (each read is a pybind call) and
        # writes the bookkeeping only when it changes. DEVIATION from an
        # "abstract state" stage: an abstract stage needs an unrestricted
        # update, which runs before the discrete updates and invalidates every
        # cache in the diagram, so the controller's force was computed twice
        # per tick (measured: the 4 pi s MSEA run took 2.57 s instead of
        # 2.14 s). As discrete state, every output is a state output port (no
        # Python call to read it) and all systems see the same pre-update
        # Context at a tick.
        # Before the first tick the metric is unknown; report "far, nothing
        # perceived" and let the first tick (at t = 0) evaluate it.
        far = metric_params[0].estimator.perception_range_m
        self._perception_range_m = far
        initial_metric = SafetyMetric(far, far, 0.0, 0.0, far, 0.0, False)
        decision = [float(initial_stage), 0.0, *(float(value) for value in initial_metric)]
        self._decision_index = self.DeclareDiscreteState(BasicVector(np.array(decision)))
        self._bookkeeping_index = self.DeclareDiscreteState(
            BasicVector([float(initial_stage), 0.0, 0.0, 0.0, math.inf])
        )
        self.DeclarePeriodicDiscreteUpdateEvent(control_period_s, 0.0, self._update)
        self.DeclareStateOutputPort("decision", self._decision_index)
        decision_ticket = {self.discrete_state_ticket(self._decision_index)}
        self.DeclareVectorOutputPort(
            "stage",
            1,
            lambda context, output: output.SetAtIndex(0, self._decision(context)[0]),
            prerequisites_of_calc=decision_ticket,
        )
        self.DeclareVectorOutputPort(
            "critical_obstacle",
            1,
            lambda context, output: output.SetAtIndex(0, self._decision(context)[1]),
            prerequisites_of_calc=decision_ticket,
        )
        self.DeclareVectorOutputPort(
            "safety_metric",
            len(METRIC_FIELDS),
            lambda context, output: output.SetFromVector(self._decision(context)[_METRIC_OFFSET:]),
            prerequisites_of_calc=decision_ticket,
        )
        for name in ("safety_metric_m", "available_distance_m"):
            index = DECISION_FIELDS.index(name)
            self.DeclareVectorOutputPort(
                name,
                1,
                lambda context, output, i=index: output.SetAtIndex(0, self._decision(context)[i]),
                prerequisites_of_calc=decision_ticket,
            )
        interaction_ticket = {self._interaction_port.ticket()}
        self.DeclareVectorOutputPort(
            "measurement_out_of_range",
            1,
            lambda context, output: output.SetAtIndex(
                0,
                0.0
                if math.hypot(*self._interaction_port.Eval(context).tolist())
                <= self._max_interaction_force_N
                else 1.0,
            ),
            prerequisites_of_calc=interaction_ticket,
        )
        self._out_of_range_count_index = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("num_measurements_out_of_range", self._out_of_range_count_index)
        self.DeclareVectorOutputPort(
            "num_switches",
            1,
            lambda context, output: output.SetAtIndex(
                0, context.get_discrete_state(self._bookkeeping_index).GetAtIndex(_SWITCHES)
            ),
            prerequisites_of_calc={self.discrete_state_ticket(self._bookkeeping_index)},
        )

    @property
    def num_obstacles(self) -> int:
        """N, the number of obstacles whose metric is evaluated."""
        return self._num_obstacles

    @property
    def max_interaction_force_N(self) -> float:
        """The force sensor's range (N)."""
        return self._max_interaction_force_N

    def num_measurements_out_of_range(self, root_context) -> int:
        """Ticks with |F_I| out of the sensor's range in a Context (as of its last update).

        Args:
            root_context: the diagram's Context (or this system's own).
        """
        context = self.GetMyContextFromRoot(root_context)
        return round(context.get_discrete_state(self._out_of_range_count_index).GetAtIndex(0))

    def _apply_bubble_shape(self, shape: list) -> None:
        """Per obstacle C_r and phi into its bubble params (NaN: the given ones)."""
        key = tuple(value if math.isfinite(value) else None for value in shape)
        if key == self._shape_applied:
            return
        params = []
        for i, base in enumerate(self._base_metric_params):
            curvature, angle = key[2 * i], key[2 * i + 1]
            bubble = base.bubble
            changes = {}
            if curvature is not None and curvature >= 0.0:
                changes["obstacle_curvature_per_m"] = curvature
            if angle is not None:
                changes["default_meeting_angle_rad"] = angle
            if changes:
                base = dataclasses.replace(base, bubble=dataclasses.replace(bubble, **changes))
            params.append(base)
        self._metric_params = tuple(params)
        self._metric_constants = critical_metric_constants(self._metric_params)
        self._bubble_memos = [[(math.nan, math.nan)] for _ in range(self._num_obstacles)]
        self._shape_applied = key

    def _decision(self, context) -> np.ndarray:
        return context.get_discrete_state(self._decision_index).get_value()

    def _update(self, context, state):
        # Runs every tick: each context access and port read is a pybind
        # call (2-3 us each inside the simulation), so every input is read
        # once, as a list, and the FsmState in one read.
        previous_stage, entry_time_s, num_switches, returns, closest_m = (
            context.get_discrete_state(self._bookkeeping_index).get_value().tolist()
        )
        now_s = context.get_time()
        estimates = self._perception_port.Eval(context).tolist()
        axes = self._axes_port.Eval(context).tolist()
        accelerations = self._acceleration_port.Eval(context).tolist()
        # |F_I| in floats (a numpy dot costs a few us a tick here); for size 1
        # it is |F_I|. A non-finite entry stays non-finite (step_fsm: contact).
        interaction_N = math.hypot(*self._interaction_port.Eval(context).tolist())
        if self._shape_port is not None:
            self._apply_bubble_shape(self._shape_port.Eval(context).tolist())
        inputs = []
        for i in range(self._num_obstacles):
            e = ESTIMATE_SIZE * i
            a = AXIS_SIZE * i
            mass_kg = axes[a + _AXIS_MASS]
            num_samples = estimates[e + 3]
            inputs.append(
                (
                    estimates[e],
                    estimates[e + 1],
                    # A non-finite count is no estimate (the safe side).
                    int(num_samples) if math.isfinite(num_samples) else 0,
                    now_s - estimates[e + _ESTIMATE_AGE_BASE],
                    axes[a + _AXIS_VELOCITY],
                    accelerations[i],
                    axes[a + _AXIS_FORCE] / mass_kg if mass_kg > 0.0 else math.nan,  # eq. (8)
                )
            )
        if self._num_obstacles == 1:
            # Eq. (7) itself: what critical_safety_metric returns for one.
            critical = 0
            metric = safety_metric(
                *inputs[0][:6], self._metric_params[0], inputs[0][6], self._bubble_memos[0]
            )
        else:
            # The first obstacle of least d (eq. (7)); an obstacle seen beyond
            # d_P is evaluated only when its lower bound does not already lose
            # (critical_safety_metric: the same decision, bit for bit).
            critical, metric = critical_safety_metric(
                inputs,
                self._metric_params,
                shortcut=self._shortcut,
                constants=self._metric_constants,
                bubble_memos=self._bubble_memos,
            )
        # A stored stage that is not 1, 2 or 3 is handled by step_fsm (the
        # conservative stage); int() of it must not raise here.
        previous = _new_tuple(
            FsmState,
            (
                int(previous_stage) if math.isfinite(previous_stage) else _AT_CONTACT,
                entry_time_s,
                int(num_switches),
                int(returns),
                closest_m,
            ),
        )
        fsm_state = step_fsm(
            previous,
            now_s,
            metric.safety_metric_m,
            interaction_N,
            self._switching,
            # The approach is over once even the critical obstacle is seen
            # beyond the perception range with fresh data (stale or missing
            # data reads as distance 0, never clear).
            obstacle_clear=metric.perceived_distance_m >= self._perception_range_m,
            # A fresh reading within d_P: the FSM's memory sees the obstacle recede.
            fresh_distance_m=metric.perceived_distance_m if metric.perceived else math.inf,
        )
        # (A stored stage that was not the one applied is rewritten too.)
        if fsm_state is not previous or previous_stage != previous.stage:
            state.set_value(self._bookkeeping_index, np.array(fsm_state, dtype=float))
        state.set_value(
            self._decision_index, np.array((float(fsm_state.stage), float(critical), *metric))
        )
        if not interaction_N <= self._max_interaction_force_N:  # NaN too
            count = context.get_discrete_state(self._out_of_range_count_index).GetAtIndex(0)
            state.set_value(self._out_of_range_count_index, np.array((count + 1.0,)))
        return _SUCCEEDED
