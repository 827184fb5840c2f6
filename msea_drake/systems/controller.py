"""TankImpedanceController: IC, SEA or MSEA as one Drake LeafSystem family."""

import math
import sys

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    EventStatus,
    LeafSystem,
    ValueProducer,
)

from msea_drake.core.axis import AXIS_SIZE
from msea_drake.core.controllers import (
    NO_STAGE,
    ControllerInput,
    ControllerState,
)
from msea_drake.core.validation import require_int_at_least, require_positive
from msea_drake.systems.stage_fsm import DECISION_FIELDS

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

_DECISION_SIZE = len(DECISION_FIELDS)
# Indices into the decision after its first two entries (stage, critical).
_AVAILABLE = DECISION_FIELDS.index("available_distance_m") - 2
_SEPARATION = DECISION_FIELDS.index("perceived_distance_m") - 2
_CLOSING = DECISION_FIELDS.index("approach_speed_m_per_s") - 2
# Stage, row, D, dbar, closing speed for a controller without stages (N = 1).
_NO_DECISION = (float(NO_STAGE), 0, math.inf, math.inf, 0.0)
# The NamedTuples of every tick built by tuple.__new__ (C): their generated
# constructors are one more Python frame each (a few us inside the
# simulation). The lengths are fixed by the code below.
_new_tuple = tuple.__new__
# Built once: constructing an EventStatus costs a pybind call per tick.
_SUCCEEDED = EventStatus.Succeeded()
_LARGEST_FINITE = sys.float_info.max


class TankImpedanceController(LeafSystem):
    """Wraps one core controller (IC, SEA, MSEA or your own) as a LeafSystem.

    Every control period T_R the core controller's ``step`` runs once, along
    the contact axis of the critical obstacle; its state (stage bookkeeping,
    Stage II plan, energy tank) lives in the Context's discrete state. The
    force is computed from the robot state of the same tick and held until
    the next one (zero-order hold, no extra delay), like Drake's own C++
    controllers. It is evaluated through one cache entry, so the plant, the
    loggers and the periodic update share a single computation per tick. Run
    the plant with a time step equal to T_R so the force is evaluated exactly
    once per period.

    All controllers have the same ports, so they drop into identical
    diagrams; IC and SEA ignore the stage.

    The safe side, for any input (finite garbage, NaN, +-inf): ``force_N``
    never exceeds the actuator's limit ``max_force_N`` in magnitude, the
    tank stays in [0, its capacity] (``msea_drake.core.tank``), and a tick
    whose contact-axis row is outside its physical range is an input fault:
    a non-finite position, velocity or reference, an effective mass or
    F_m,u outside (0, inf), or F_m,u above ``max_force_N``. A fault is
    flagged on ``input_fault`` and counted in ``num_input_faults``; its
    action is the core controller's fault path (zero force for a
    non-finite robot state or a mass or F_m,u that cannot be used, without
    charging the tank: the drain stops; pure damping for a non-finite
    reference), and an F_m,u above the actuator's limit is clamped to it.

    Input ports:
        contact_axes: N rows of ``AXIS_FIELDS`` (``msea_drake.core.axis``):
            m_u, F_m,u, position, velocity (approach positive) and reference
            along each obstacle's contact axis.
        decision: the StageFsm's ``decision`` (``DECISION_FIELDS``): the
            stage (1, 2 or 3; another value, e.g. NaN, is applied as Stage
            III), the critical obstacle whose axis the law acts along, and
            its metric (dbar - d_O for Stage II planning). Required for MSEA
            and whenever N > 1; IC and SEA with N = 1 may leave it
            unconnected.

    Output ports:
        force_N: F_C (N) along the critical axis for the current tick, to the
            actuator (computed from the inputs of this tick: direct
            feedthrough). On the slider the axis is +x.
        applied_force_N: F_C (N) commanded at the last tick, i.e. the force
            held since then (use this one for estimates such as the robot
            acceleration: it never re-runs the controller).
        stiffness_N_per_m, damping_N_s_per_m: k and b (eqs. 12-21) of the
            last tick.
        total_energy_J: E_tot, eq. (5), of the last tick.
        power_W: P_c, eq. (6), of the last tick.
        tank_energy_J: H(s), eqs. (22)-(24) (0 for IC and SEA).
        applied_stage: the stage applied at the last tick (0 for IC and SEA).
        telemetry: ``TELEMETRY_FIELDS``: the last tick's time (s) and the
            values above, latched in the state (a state output port).
        input_fault: 1.0 when the current tick's contact-axis row is an input
            fault (see above), else 0.0 (direct feedthrough, like
            ``force_N``).
        num_input_faults: the ticks with an input fault so far (a state
            output port).

    Args:
        controller: the core controller (``Controller`` protocol).
        control_period_s: T_R (s); None: the controller's robot's.
        num_obstacles: N, the contact axes on the input.
        max_force_N: the actuator's force limit along the axis (N), finite
            and > 0: ``force_N`` stays within +-max_force_N whatever the
            input, and a larger F_m,u is clamped to it. The slider passes
            its actuator's effort limit F_m (``robot.max_force_N``, the
            plant's own clamp). None (default): no limit of its own; the
            force stays within the input's F_m,u (an arm's, from its torque
            limits, whose task controller clamps the joint torques).
    """

    def __init__(
        self,
        controller,
        control_period_s: float | None = None,
        num_obstacles: int = 1,
        *,
        max_force_N: float | None = None,
    ):
        super().__init__()
        for attribute in ("initial_state", "step", "has_stages"):
            if not hasattr(controller, attribute):
                raise ValueError(
                    f"controller = {controller!r} is not allowed: it must follow the "
                    "msea_drake.core.controllers.Controller protocol (initial_state, step, "
                    "has_stages)"
                )
        self._controller = controller
        if control_period_s is None:
            control_period_s = controller.robot.control_period_s
        period_s = control_period_s
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise ValueError(f"control_period_s = {period_s!r} is out of range: it must be > 0")
        self._num_obstacles = require_int_at_least("num_obstacles", num_obstacles, 1)
        if max_force_N is not None:
            max_force_N = require_positive("max_force_N", max_force_N)
        self._max_force_N = max_force_N
        # The largest |F_C| and F_m,u let through (module doc).
        self._force_cap_N = _LARGEST_FINITE if max_force_N is None else max_force_N
        # A controller may read the FSM's decision (separation, closing speed)
        # without having stages of its own (SSM): ``reads_decision``.
        self._reads_decision = (
            getattr(controller, "reads_decision", controller.has_stages) or self._num_obstacles > 1
        )
        self._axes_port = self.DeclareVectorInputPort(
            "contact_axes", AXIS_SIZE * self._num_obstacles
        )
        self._decision_port = self.DeclareVectorInputPort("decision", _DECISION_SIZE)
        self._state_index = self.DeclareDiscreteState(
            BasicVector(np.array(controller.initial_state(), dtype=float))
        )
        # The axis (critical obstacle) of the last tick: each axis has its
        # own position coordinate, so the tank's exact work F (x_k - x_k-1)
        # must not be taken across a switch of axis (-1: none yet).
        self._row_index = self.DeclareDiscreteState(BasicVector(np.array([-1.0])))
        self._tick = self.DeclareCacheEntry(
            "control tick",
            ValueProducer(
                allocate=lambda: AbstractValue.Make(object()),
                calc=self._calc_tick,
            ),
            prerequisites_of_calc={
                self.time_ticket(),
                self.discrete_state_ticket(self._state_index),
                self.discrete_state_ticket(self._row_index),
                self._axes_port.ticket(),
                self._decision_port.ticket(),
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
        self.DeclareVectorOutputPort(
            "input_fault",
            1,
            lambda context, output: output.SetAtIndex(
                0, 1.0 if self._tick.Eval(context)[4] else 0.0
            ),
            prerequisites_of_calc={self._tick.ticket()},
        )
        self._fault_count_index = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("num_input_faults", self._fault_count_index)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._update)
        #: Diagnostics only (not state): how often the law ran. A test checks
        #: that it runs exactly once per plant step.
        self.num_ticks_computed = 0

    @property
    def controller(self):
        """The wrapped core controller."""
        return self._controller

    @property
    def num_obstacles(self) -> int:
        """N, the number of contact axes on the input."""
        return self._num_obstacles

    @property
    def max_force_N(self) -> float | None:
        """The actuator's force limit along the axis (N), or None."""
        return self._max_force_N

    def num_input_faults(self, root_context) -> int:
        """Ticks with an input fault in a Context (as of its last update).

        Args:
            root_context: the diagram's Context (or this system's own).
        """
        context = self.GetMyContextFromRoot(root_context)
        return round(context.get_discrete_state(self._fault_count_index).GetAtIndex(0))

    def _calc_tick(self, context, value):
        # Runs every tick: each context access and port read is a pybind
        # call, so every input is read once, as a list.
        self.num_ticks_computed += 1
        state = _new_tuple(
            ControllerState, context.get_discrete_state(self._state_index).get_value().tolist()
        )
        axes = self._axes_port.Eval(context).tolist()
        if self._reads_decision:
            stage, critical, *metric = self._decision_port.Eval(context).tolist()
            # A bad index (NaN, out of range) falls back to the first axis.
            row = int(critical) if 0 <= critical < self._num_obstacles else 0
            distance = metric[_AVAILABLE]
            separation = metric[_SEPARATION]
            closing = metric[_CLOSING]
        else:
            stage, row, distance, separation, closing = _NO_DECISION
        start = AXIS_SIZE * row
        mass, max_force, position, velocity, reference = axes[start : start + AXIS_SIZE]
        # The input fault of the class doc: plain float tests, one tick's row.
        cap_N = self._force_cap_N
        fault = not (
            math.isfinite(position)
            and math.isfinite(velocity)
            and math.isfinite(reference)
            and 0.0 < mass < math.inf
            and 0.0 < max_force <= cap_N
        )
        if fault and max_force > cap_N and self._max_force_N is not None:
            max_force = cap_N  # more than the actuator can: its limit (+inf too)
        if self._num_obstacles > 1:
            previous_row = context.get_discrete_state(self._row_index).GetAtIndex(0)
            if previous_row >= 0 and previous_row != row:
                # A new axis: no work is done "between" two coordinates (a
                # jump of up to metres in x would drain or fill the tank).
                state = state._replace(position_m=position)
        now_s = context.get_time()
        new_state, out = self._controller.step(
            state,
            _new_tuple(
                ControllerInput,
                (
                    now_s,
                    position,
                    velocity,
                    reference,
                    mass,
                    max_force,
                    stage,
                    distance,
                    separation,
                    closing,
                    row,
                ),
            ),
        )
        force_N = out.force_N
        if not -cap_N <= force_N <= cap_N:
            # Only a controller that breaks its own F_m,u bound gets here
            # (NaN included): the actuator's limit, held as the force.
            force_N = min(max(force_N, -cap_N), cap_N) if force_N == force_N else 0.0
            out = out._replace(force_N=force_N)
            new_state = new_state._replace(force_N=force_N)
        # The tick's time goes with it: the update need not read it again.
        value.set_value((new_state, out, float(row), now_s, fault))

    def _update(self, context, discrete_state):
        new_state, out, row, now_s, fault = self._tick.Eval(context)
        discrete_state.set_value(self._state_index, np.array(new_state))
        if self._num_obstacles > 1:
            discrete_state.set_value(self._row_index, np.array((row,)))
        discrete_state.set_value(self._latched_index, np.array((now_s, *out, new_state.stage)))
        discrete_state.set_value(self._applied_force_index, np.array((out.force_N,)))
        if fault:
            count = context.get_discrete_state(self._fault_count_index).GetAtIndex(0)
            discrete_state.set_value(self._fault_count_index, np.array((count + 1.0,)))
        return _SUCCEEDED
