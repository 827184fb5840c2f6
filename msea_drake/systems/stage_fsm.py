"""StageFsm: the safety metric of eq. (7) and the stage FSM of Remark 8."""

import numpy as np
from pydrake.common.value import Value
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

    The stage and metric outputs are state outputs (updated at each tick),
    so there is no direct feedthrough and no algebraic loop with the
    controller. The controller therefore sees the stage decided at the
    previous tick (one control period of latency, as in a pipelined loop).

    Input ports:
        perception: PerceptionEstimator ``estimate`` vector
            (``ESTIMATE_FIELDS``).
        robot_state: [x_R (m), xdot_R (m/s)] along the approach direction.
        control_force_N: F_C (N) commanded by the controller.
        interaction_force_N: F_I (N), measured.

    Output ports:
        stage: 1, 2 or 3 (``Stage``).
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
        # The stage is the abstract state (an IntEnum, cheap to copy); the
        # bookkeeping and the metric of the last tick are a discrete vector:
        # [stage entry time (s), number of switches, METRIC_FIELDS...].
        # Before the first tick the metric is unknown; report "far, nothing
        # perceived" and let the first tick (at t = 0) evaluate it.
        far = metric_params.estimator.perception_range_m
        initial_metric = SafetyMetric(far, far, 0.0, 0.0, far, 0.0, False)
        self._stage_index = self.DeclareAbstractState(Value[object](Stage(initial_stage)))
        self._data_index = self.DeclareDiscreteState(
            BasicVector(np.array([0.0, 0.0, *map(float, initial_metric)]))
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(control_period_s, 0.0, self._update)
        stage_ticket = {self.abstract_state_ticket(self._stage_index)}
        data_ticket = {self.discrete_state_ticket(self._data_index)}
        self.DeclareVectorOutputPort(
            "stage",
            1,
            lambda context, output: output.SetAtIndex(0, float(self._stage(context))),
            prerequisites_of_calc=stage_ticket,
        )
        self.DeclareVectorOutputPort(
            "safety_metric",
            len(METRIC_FIELDS),
            lambda context, output: output.SetFromVector(self._data(context)[2:]),
            prerequisites_of_calc=data_ticket,
        )
        self.DeclareVectorOutputPort(
            "safety_metric_m",
            1,
            lambda context, output: output.SetAtIndex(0, self._data(context)[2]),
            prerequisites_of_calc=data_ticket,
        )
        self.DeclareVectorOutputPort(
            "available_distance_m",
            1,
            lambda context, output: output.SetAtIndex(
                0, self._data(context)[2 + _AVAILABLE_DISTANCE_INDEX]
            ),
            prerequisites_of_calc=data_ticket,
        )
        self.DeclareVectorOutputPort(
            "num_switches",
            1,
            lambda context, output: output.SetAtIndex(0, self._data(context)[1]),
            prerequisites_of_calc=data_ticket,
        )

    def _stage(self, context) -> Stage:
        return context.get_abstract_state(self._stage_index).get_value()

    def _data(self, context) -> np.ndarray:
        return context.get_discrete_state(self._data_index).get_value()

    def _update(self, context, state):
        previous_stage = self._stage(context)
        entry_time_s, num_switches = self._data(context)[:2].tolist()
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
            state.get_mutable_abstract_state(self._stage_index).set_value(stage)
        state.get_mutable_discrete_state(self._data_index).set_value(
            [entry_time_s, num_switches, *metric]
        )
        return EventStatus.Succeeded()
