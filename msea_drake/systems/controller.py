"""TankImpedanceController: IC, SEA or MSEA as one Drake LeafSystem family."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    EventStatus,
    LeafSystem,
    ValueProducer,
)

from msea_drake.core.controllers import (
    NO_STAGE,
    ControllerInput,
    ControllerState,
    ImpedanceController,
    MseaController,
    SeaController,
)

#: Layout of the ``telemetry`` output port.
TELEMETRY_FIELDS = (
    "tick_time_s",
    "force_N",
    "stiffness_N_per_m",
    "damping_N_s_per_m",
    "total_energy_J",
    "power_W",
    "tank_energy_J",
    "applied_stage",
)

CONTROLLER_TYPES = (ImpedanceController, SeaController, MseaController)


class TankImpedanceController(LeafSystem):
    """Wraps one of the core controllers (IC, SEA, MSEA) as a LeafSystem.

    Every control period T_R the core controller's ``step`` runs once; its
    state (stage bookkeeping, Stage II plan, energy tank) lives in the
    Context's discrete state. The force is computed from the robot state of
    the same tick and held until the next one (zero-order hold, no extra
    delay), like Drake's own C++ controllers. It is evaluated through one
    cache entry, so the plant, the loggers and the periodic update share a
    single computation per tick. Run the plant with a time step equal to T_R
    so the force is evaluated exactly once per period.

    All three controllers have the same ports, so they drop into identical
    diagrams; IC and SEA ignore ``stage`` and ``available_distance_m`` (they
    may be left unconnected).

    Input ports:
        robot_state: [x_R (m), xdot_R (m/s)].
        reference_position_m: x_V (m).
        stage: 1, 2 or 3 from the StageFsm (required for MSEA; IC and SEA
            ignore it, so it may stay unconnected there). A value other than
            1, 2, 3 (e.g. NaN) is applied as Stage III, the conservative one.
        available_distance_m: dbar - d_O (m) for Stage II planning
            (required for MSEA, ignored by IC and SEA).

    Output ports:
        force_N: F_C (N) for the current tick, to the actuator (computed from
            the inputs of this tick: direct feedthrough).
        applied_force_N: F_C (N) commanded at the last tick, i.e. the force
            held since then (use this one for estimates such as the robot
            acceleration in the StageFsm: it never re-runs the controller).
        stiffness_N_per_m, damping_N_s_per_m: k and b (eqs. 12-21) of the
            last tick.
        total_energy_J: E_tot, eq. (5), of the last tick.
        power_W: P_c, eq. (6), of the last tick.
        tank_energy_J: H(s), eqs. (22)-(24) (0 for IC and SEA).
        applied_stage: the stage applied at the last tick (0 for IC and SEA).
        telemetry: ``TELEMETRY_FIELDS``: the last tick's time (s) and the
            values above, latched in the state (a state output port).
    """

    def __init__(self, controller, control_period_s: float | None = None):
        super().__init__()
        if not isinstance(controller, CONTROLLER_TYPES):
            raise ValueError(
                f"controller = {controller!r} is not allowed: it must be one of "
                f"{[kind.__name__ for kind in CONTROLLER_TYPES]}"
            )
        self._controller = controller
        period_s = (
            controller.robot.control_period_s if control_period_s is None else control_period_s
        )
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise ValueError(f"control_period_s = {period_s!r} is out of range: it must be > 0")
        self._robot_state_port = self.DeclareVectorInputPort("robot_state", 2)
        self._reference_port = self.DeclareVectorInputPort("reference_position_m", 1)
        self._stage_port = self.DeclareVectorInputPort("stage", 1)
        self._distance_port = self.DeclareVectorInputPort("available_distance_m", 1)
        self._state_index = self.DeclareDiscreteState(
            BasicVector(np.array(controller.initial_state(), dtype=float))
        )
        self._tick = self.DeclareCacheEntry(
            "control tick",
            ValueProducer(
                allocate=lambda: AbstractValue.Make(object()),
                calc=self._calc_tick,
            ),
            prerequisites_of_calc={
                self.time_ticket(),
                self.discrete_state_ticket(self._state_index),
                self._robot_state_port.ticket(),
                self._reference_port.ticket(),
                self._stage_port.ticket(),
                self._distance_port.ticket(),
            },
        )
        self.DeclareVectorOutputPort(
            "force_N",
            1,
            lambda context, output: output.SetAtIndex(0, self._tick.Eval(context)[1].force_N),
            prerequisites_of_calc={self._tick.ticket()},
        )
        # What the last tick commanded, latched in the state: reading these
        # never re-runs the controller (loggers, the FSM).
        # Before the first tick: the initial stage and stiffness, no force.
        initial = controller.initial_state()
        latched = np.zeros(len(TELEMETRY_FIELDS))
        latched[TELEMETRY_FIELDS.index("stiffness_N_per_m")] = initial.stiffness_N_per_m
        latched[TELEMETRY_FIELDS.index("tank_energy_J")] = initial.tank_energy_J
        latched[TELEMETRY_FIELDS.index("applied_stage")] = initial.stage
        self._latched_index = self.DeclareDiscreteState(BasicVector(latched))
        self._applied_force_index = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("applied_force_N", self._applied_force_index)
        latched_ticket = {self.discrete_state_ticket(self._latched_index)}
        for index, name in enumerate(TELEMETRY_FIELDS[2:], start=2):
            self.DeclareVectorOutputPort(
                name,
                1,
                lambda context, output, i=index: output.SetAtIndex(
                    0, context.get_discrete_state(self._latched_index).GetAtIndex(i)
                ),
                prerequisites_of_calc=latched_ticket,
            )
        self.DeclareStateOutputPort("telemetry", self._latched_index)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._update)

    @property
    def controller(self):
        """The wrapped core controller."""
        return self._controller

    def _calc_tick(self, context, value):
        state = ControllerState._make(
            context.get_discrete_state(self._state_index).get_value().tolist()
        )
        robot_state = self._robot_state_port.Eval(context)
        if self._controller.has_stages:
            stage = float(self._stage_port.Eval(context)[0])
            distance = float(self._distance_port.Eval(context)[0])
        else:
            stage, distance = float(NO_STAGE), math.inf
        inputs = ControllerInput(
            context.get_time(),
            float(robot_state[0]),
            float(robot_state[1]),
            float(self._reference_port.Eval(context)[0]),
            stage,
            distance,
        )
        value.set_value(self._controller.step(state, inputs))

    def _update(self, context, discrete_state):
        new_state, out = self._tick.Eval(context)
        discrete_state.set_value(self._state_index, new_state)
        discrete_state.set_value(self._latched_index, (context.get_time(), *out, new_state.stage))
        discrete_state.set_value(self._applied_force_index, (out.force_N,))
        return EventStatus.Succeeded()
