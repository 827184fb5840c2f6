"""StageFsm: the safety metric of eq. (7) and the stage FSM of Remark 8."""

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from msea_drake.core.fsm import Stage, StageSwitchingParams, next_stage
from msea_drake.core.metric import SafetyMetric, SafetyMetricParams, safety_metric
from msea_drake.core.validation import require_positive
from msea_drake.systems.perception import ESTIMATE_FIELDS

#: Layout of the ``safety_metric`` output port (SafetyMetric field order).
METRIC_FIELDS = SafetyMetric._fields
_AVAILABLE_DISTANCE_INDEX = METRIC_FIELDS.index("available_distance_m")


class StageFsm(LeafSystem):
    """Evaluates eq. (7) every control period and switches stages (Fig. 7).

    The robot acceleration used by d_R (Remark 3) is taken from eq. (1):
    xddot_R = (F_C + F_I) / m_R, with the commanded force and the measured
    interaction force; no acceleration sensor is needed.

    The stage and metric outputs are state output ports (updated at each
    tick), so there is no direct feedthrough and no algebraic loop with the
    controller. The controller therefore sees the stage decided at the
    previous tick (one control period of latency, as in a pipelined loop).
    All state is in the Context (discrete state, see the constructor).

    Input ports:
        perception: PerceptionEstimator ``estimate`` vector
            (``ESTIMATE_FIELDS``).
        robot_state: [x_R (m), xdot_R (m/s)] along the approach direction.
        control_force_N: F_C (N) commanded by the controller.
        interaction_force_N: F_I (N), measured.

    Output ports:
        stage: 1.0, 2.0 or 3.0 (``Stage``).
        safety_metric: ``METRIC_FIELDS`` (m, m/s, 1.0/0.0 for perceived).
        safety_metric_m: d of eq. (7) (m).
        available_distance_m: dbar - d_O (m), the room for Stage II braking.
        num_switches: stage switches so far.
    """

    def __init__(
        self,
        metric_params: SafetyMetricParams,
        switching: StageSwitchingParams,
        mass_kg: float,
        control_period_s: float,
        initial_stage: Stage = Stage.FREE_MOTION,
    ):
        super().__init__()
        if not isinstance(metric_params, SafetyMetricParams):
            raise ValueError(
                f"metric_params = {metric_params!r} is not allowed: it must be a SafetyMetricParams"
            )
        if not isinstance(switching, StageSwitchingParams):
            raise ValueError(
                f"switching = {switching!r} is not allowed: it must be a StageSwitchingParams"
            )
        self._metric_params = metric_params
        self._switching = switching
        self._inverse_mass = 1.0 / require_positive("mass_kg", mass_kg)
        require_positive("control_period_s", control_period_s)
        self._perception_port = self.DeclareVectorInputPort("perception", len(ESTIMATE_FIELDS))
        self._state_port = self.DeclareVectorInputPort("robot_state", 2)
        self._force_port = self.DeclareVectorInputPort("control_force_N", 1)
        self._interaction_port = self.DeclareVectorInputPort("interaction_force_N", 1)
        # State (all discrete, updated together once per tick): the stage, the
        # metric of the last tick, dbar - d_O for the controller, and
        # [stage entry time (s), number of switches]. DEVIATION from the
        # architecture's "abstract state": an abstract stage needs an
        # unrestricted update, which runs before the discrete updates and
        # invalidates every cache in the diagram, so the controller's force was
        # computed twice per tick (measured: the 4 pi s MSEA run took 2.57 s
        # instead of 2.14 s). As discrete state, every output is a state output
        # port (no Python call to read it) and all systems see the same
        # pre-update Context at a tick.
        # Before the first tick the metric is unknown; report "far, nothing
        # perceived" and let the first tick (at t = 0) evaluate it.
        far = metric_params.estimator.perception_range_m
        initial_metric = SafetyMetric(far, far, 0.0, 0.0, far, 0.0, False)
        self._stage_index = self.DeclareDiscreteState(BasicVector([float(initial_stage)]))
        self._metric_index = self.DeclareDiscreteState(
            BasicVector(np.array([float(value) for value in initial_metric]))
        )
        self._distance_index = self.DeclareDiscreteState(BasicVector([far]))
        self._bookkeeping_index = self.DeclareDiscreteState(BasicVector([0.0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(control_period_s, 0.0, self._update)
        self.DeclareStateOutputPort("stage", self._stage_index)
        self.DeclareStateOutputPort("safety_metric", self._metric_index)
        self.DeclareStateOutputPort("available_distance_m", self._distance_index)
        self.DeclareVectorOutputPort(
            "safety_metric_m",
            1,
            lambda context, output: output.SetAtIndex(
                0, context.get_discrete_state(self._metric_index).GetAtIndex(0)
            ),
            prerequisites_of_calc={self.discrete_state_ticket(self._metric_index)},
        )
        self.DeclareVectorOutputPort(
            "num_switches",
            1,
            lambda context, output: output.SetAtIndex(
                0, context.get_discrete_state(self._bookkeeping_index).GetAtIndex(1)
            ),
            prerequisites_of_calc={self.discrete_state_ticket(self._bookkeeping_index)},
        )

    def _update(self, context, state):
        previous_stage = Stage(int(context.get_discrete_state(self._stage_index).GetAtIndex(0)))
        entry_time_s, num_switches = (
            context.get_discrete_state(self._bookkeeping_index).get_value().tolist()
        )
        now_s = context.get_time()
        estimate = self._perception_port.Eval(context).tolist()
        velocity = float(self._state_port.Eval(context)[1])
        interaction_N = float(self._interaction_port.Eval(context)[0])
        acceleration = (float(self._force_port.Eval(context)[0]) + interaction_N) * (
            self._inverse_mass
        )  # eq. (1)
        metric = safety_metric(
            estimate[0],
            estimate[1],
            int(estimate[3]),
            now_s - estimate[4],
            velocity,
            acceleration,
            self._metric_params,
        )
        stage = next_stage(
            previous_stage,
            now_s - entry_time_s,
            metric.safety_metric_m,
            interaction_N,
            self._switching,
        )
        if stage != previous_stage:
            entry_time_s, num_switches = now_s, num_switches + 1
            state.set_value(self._stage_index, (float(stage),))
            state.set_value(self._bookkeeping_index, (entry_time_s, num_switches))
        state.set_value(self._metric_index, metric)
        state.set_value(self._distance_index, (metric.available_distance_m,))
        return EventStatus.Succeeded()
