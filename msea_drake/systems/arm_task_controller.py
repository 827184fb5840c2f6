"""ArmTaskController: the arm's projection onto u and the task-space torque.

One LeafSystem carries the arm's side of the MSEA stack (``Scene`` hooks of
``msea_drake.scenes.arm.diagram``). Once per control tick, in one cache entry, it
evaluates the robot model on its own robot-only plant (M(q), the TCP's
spatial Jacobian, gravity and bias forces) and, for each obstacle i, the
translational Jacobian of the robot's closest point C_i (the range sensor's
witness point, given in the frame of the robot geometry it lies on, so its
body and body-frame position need no query), and projects
(``msea_drake.core.projection``):

- u_i: the sensor's unit normal from C_i toward obstacle i;
- m_u,i = 1 / (J_u M^-1 J_u^T), F_m,u,i = min_j tau_max,j / |J_u,j|,
  v_u,i = J_u v (approach positive), all at C_i;
- the position along u_i: s_i, the running sum of T_R v_u,i (the discrete
  plant advances q by T_R v of the new step, so this is the exact
  displacement of C_i along the axis, and the tank's work, eq. (22), is
  F_u times it even while u turns); it is held between ticks by a C++
  ZeroOrderHold fed back into ``axis_state``, with the last trusted u_i:
  Drake's signed-distance gradient, hence the sensor's normal, is NaN when
  two capsules touch exactly (distance 0) and can point anywhere within a
  few micrometres of it (measured: a normal turned by 85 degrees for one
  tick at the first touch), so while the witness points are closer than
  ``_TRUSTED_GAP_M`` the last axis is kept;
- the reference along u_i: s_i + u_i . (p_ref - p_TCP), the TCP's task
  error projected on u_i.

These rows (``msea_drake.core.axis.AXIS_FIELDS``) go to the unchanged stack.
The controller's scalar force F_u along the critical obstacle's axis (the
FSM's choice) comes back and is turned into joint torques:

    F_o = (I - u u^T)(k_p e + b_p (xdot_ref - xdot))     (orthogonal, at the TCP)
    M_r = K_r e_R - B_r omega                           (orientation hold)
    tau_o = J_E^T [M_r; F_o] + N^T tau_0                (task and posture)
    tau = tau_o + J_u^T (F_u - w m_u J_u M^-1 tau_o) - tau_g + C(q, v) v

with the dynamically consistent null-space posture term N^T tau_0
(tau_0 = k_q (q_0 - q) - b_q v), gravity and Coriolis compensation, clamped
to the torque limits. The term - m_u J_u M^-1 tau_o removes whatever
acceleration the orthogonal, orientation and posture torques would give the
closest point C along u (the operational-space inertia couples directions
when C is not the TCP), so that along u the robot obeys the law's own
model, eq. (1): m_u a_u = F_u + F_I. Without it, a prototype's Stage II
braking was undone within 20 ms: the orthogonal impedance accelerated C
along u again (0.30 -> 0.42 m/s) with F_u ~ 0. With ``orthogonal_law="sea"`` the orthogonal
impedance of the SEA baseline obeys its energy and power limits on the task
energy (see docs/arm.md).

MSEA's neighbour guard (``neighbour_guard``; ``msea_drake.core.neighbour_guard``)
adds, in Stages II and III, - F_i J_u,i^T for every obstacle i other than
the critical one: a damper on C_i's approach along u_i above the allowed
speed. It is added after the decoupling, which would cancel it along u where
u_i and u are nearly parallel (the measured case); its sum is the
``neighbour_guard_force_N`` of ``task_telemetry``. Its press limit caps, once
F_u is known (the actuation output), the command's press on every other
obstacle that touches at eq. (20)'s steady bound (``press_limits_N``).

The decoupling is dynamic: it cancels an acceleration. In Stage III at rest
(a part pressed against the table, the orthogonal error held by friction)
nothing accelerates, and the term is a static force along u on the person
on top of the law's F_u, outside eq. (20)'s bound and the tank: on the
clamp the orthogonal impedance's 0.66 N along x gave -0.99 N, and the hand
carried 1.15 x eq. (20)'s force. So in the FSM's Stage III its weight w
falls linearly to 0 as the TCP's speed falls below ``_REST_SPEED_M_PER_S``
(5 mm/s, the clamp's stop speed); elsewhere w = 1. At rest the force on the
person along u is then the law's own, for every controller (docs/arm.md,
"Clamping"). The shipped transient, whole-body, hover and push runs and the
third-party arms' runs never rest in Stage III: their figures are unchanged to
the last digit.

Faults: the robot state, the reference, the held axis state and the stack's
forces are checked before anything reaches Drake. Drake's
``SetPositionsAndVelocities`` asserts ``AllFinite``, and a failed assertion
arrives in Python as ``SystemExit``, which ends the process (an ``except
Exception`` does not catch it). A tick with a non-finite one of these inputs,
or whose arithmetic overflowed (a vector's sum is not finite), commands the
safe action instead of the law:

- gravity compensation only, -tau_g(q), clamped to the torque limits, when q
  is finite: no velocity, task or posture term (they need the state that
  failed, or would amplify a bad command), and the arm does not sag onto the
  human as it would with no torque;
- zero torque when q itself is not finite: tau_g(q) cannot be evaluated.

Every output stays finite (the held axes, m_cap and v_u = 0 along each
axis). The ``fault`` output is 1 from the first such tick on: a discrete
state latches it, because a non-finite state or command means the estimator,
the wiring or the stack is broken, and a later finite sample does not prove
it recovered; a supervisor or a logger that samples slower than the tick must
still see it. Only the flag latches: the law resumes on the first tick whose
inputs are finite again. Non-finite sensor data (a NaN normal at an exact
touch, a missing witness point) is not a fault: the last trusted axis, or the
TCP, stands in as before.

Speed: one cache entry per tick does all of it except adding the law's new
F_u (the actuation output): the model, the projection, the orthogonal and
posture torques along the FSM's critical axis, the approach accelerations
and the telemetry; the outputs only copy from it. The decision and the held
axis force it reads are state outputs upstream, so they change only at the
tick and the entry is evaluated once. Nothing allocates an n x n projector
or an inverse. The closest points that lie on one body (several parts of a
person are often closest to the same link) share one
``CalcJacobianTranslationalVelocity`` call with a 3 x k matrix of points:
Drake forms each point's rows exactly as for that point alone (the runs are
bit-identical), and the whole-body scenario's 11 calls a tick become 2-4.
"""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import IsPositiveDefinite, RollPitchYaw, inv
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem, ValueProducer

from msea_drake.core import laws
from msea_drake.core.axis import AXIS_SIZE
from msea_drake.core.fsm import Stage
from msea_drake.core.kinetic_guard import KineticGuardParams, guard_rate_per_s
from msea_drake.core.neighbour_guard import (
    NeighbourGuardParams,
    neighbour_guard_force_N,
    press_excess_N,
)
from msea_drake.core.projection import ContactAxisProjector, project_axes
from msea_drake.core.validation import require_int_at_least, require_positive
from msea_drake.systems.range_sensor import CLOSEST_PAIR_FIELDS, CLOSEST_PAIR_SIZE
from msea_drake.systems.stage_fsm import DECISION_FIELDS

#: Layout of the ``task_telemetry`` output.
TASK_TELEMETRY_FIELDS = (
    "tcp_x_m",
    "tcp_y_m",
    "tcp_z_m",
    "reference_x_m",
    "reference_y_m",
    "reference_z_m",
    "axis_x",
    "axis_y",
    "axis_z",
    "closest_x_m",
    "closest_y_m",
    "closest_z_m",
    "effective_mass_kg",
    "max_force_N",
    "approach_speed_m_per_s",
    "axis_error_m",
    "critical_obstacle",
    "neighbour_guard_force_N",
    "kinetic_energy_J",
    "kinetic_guard_rate_per_s",
)
#: The ``decision`` row's critical-obstacle index.
_CRITICAL = DECISION_FIELDS.index("critical_obstacle")
# Offsets into one obstacle's row of the sensor's ``closest_pairs``.
_GAP = CLOSEST_PAIR_FIELDS.index("gap_m")
_NORMAL = CLOSEST_PAIR_FIELDS.index("normal_x")
_ROBOT_POINT = CLOSEST_PAIR_FIELDS.index("robot_point_x_m")
_GEOMETRY_INDEX = CLOSEST_PAIR_FIELDS.index("robot_geometry_index")
_POINT_IN_GEOMETRY = CLOSEST_PAIR_FIELDS.index("robot_point_in_geometry_x_m")
#: |gap| (m) below which the sensor's normal is not trusted (module doc).
_TRUSTED_GAP_M = 2e-4
#: The ``decision`` row's stage, and Stage III's value there.
_STAGE = DECISION_FIELDS.index("stage")
_AT_CONTACT = float(Stage.AT_CONTACT)
#: The stages in which the neighbour guard acts (II and III; module doc).
_GUARDED_FROM = float(Stage.COLLISION_EXPECTED)
#: TCP speed (m/s) below which, in Stage III, the decoupling fades out (module doc).
_REST_SPEED_M_PER_S = 0.005


_ORIGIN = np.zeros(3)


def _orthogonal_norm(x: list, u: list) -> float:
    """|x - (u . x) u| for 3 floats each."""
    along = u[0] * x[0] + u[1] * x[1] + u[2] * x[2]
    return math.sqrt(sum((x[i] - along * u[i]) ** 2 for i in range(3)))


class _Tick:
    """What one tick's model evaluation leaves for the outputs (not state)."""

    __slots__ = (
        "acceleration",
        "axis_jacobian",
        "base_torque",
        "fault",
        "gravity_torque",
        "next_state",
        "presses",
        "rows",
        "safe_torque",
        "telemetry",
        "torque_without_axis_force",
    )


class _Command:
    """The tick's joint torque and whether it is the safe action (not state)."""

    __slots__ = ("fault", "torque")


class ArmTaskController(LeafSystem):
    """Projection onto the contact axes and the task-space torque (module doc).

    Input ports:
        robot_state: [q (rad), v (rad/s)] (14).
        reference: [p_ref (m), dp_ref/dt (m/s)] (6), world.
        closest_pairs: the RangeSensor's ``closest_pairs`` (N rows of
            ``CLOSEST_PAIR_FIELDS``): the gap, u_i, C_i in world and in the
            frame of the robot geometry it lies on, and that geometry.
        axis_state: [s_i (N), u_i (3 N)] of the last tick, from the
            ZeroOrderHold.
        decision: the StageFsm's ``decision`` (its critical obstacle); read
            by every output (connect it, e.g. with ``connect_actuation``).
        axis_force_N: the stack controller's F_u along the critical axis (1).
        applied_axis_force_N: F_u held since the last tick (1); read by
            every output.

    Output ports:
        contact_axes: N rows of ``AXIS_FIELDS``.
        approach_acceleration_m_per_s2: (u_i . u_c) F_u,held / m_u,i (N):
            the acceleration the held axis force gives C_i along u_i
            (eq. (1) along the axis, without the contact force).
        next_axis_state: [s_i (N), u_i (3 N)] of this tick, to the
            ZeroOrderHold.
        actuation: joint torques (7) (N m), clamped to the limits; the safe
            action (module doc) on a faulted tick.
        task_telemetry: ``TASK_TELEMETRY_FIELDS`` of this tick, along the
            critical axis; ``kinetic_energy_J`` (the arm's T) and
            ``kinetic_guard_rate_per_s`` (beta) in the FSM's Stage III, 0
            elsewhere.
        fault: 1 from the first tick whose robot state, reference, axis
            state or axis forces were not finite (or overflowed) on, else 0;
            latched in a discrete state (module doc).
    """

    def __init__(
        self,
        control_plant,
        robot_geometries,
        num_obstacles: int,
        *,
        control_period_s: float,
        stiffness_N_per_m: float,
        damping_N_s_per_m: float,
        rotational_stiffness_N_m_per_rad: float,
        rotational_damping_N_m_s_per_rad: float,
        posture_position_rad,
        posture_stiffness_N_m_per_rad: float,
        posture_damping_N_m_s_per_rad: float,
        reference_orientation_rpy_rad=(math.pi, 0.0, 0.0),
        sea_limits=None,
        neighbour_guard: NeighbourGuardParams | None = None,
        press_limits_N=None,
        kinetic_guard: KineticGuardParams | None = None,
        kinetic_energy_limit_J: float | None = None,
    ):
        """Builds the system.

        Args:
            control_plant: an ``ArmControlPlant`` (robot-only plant, TCP frame,
                torque limits).
            robot_geometries: per robot geometry of the range sensor, in its
                ``robot_geometry_ids`` order: (name of the body it is
                attached to, X_BG its pose in that body's frame).
            num_obstacles: N >= 1.
            control_period_s: T_R (s), > 0 (= the plant step).
            stiffness_N_per_m: k_p (N/m).
            damping_N_s_per_m: b_p (N s/m).
            rotational_stiffness_N_m_per_rad: K_r.
            rotational_damping_N_m_s_per_rad: B_r.
            posture_position_rad: q_0 (7).
            posture_stiffness_N_m_per_rad: k_q.
            posture_damping_N_m_s_per_rad: b_q.
            reference_orientation_rpy_rad: the TCP's reference orientation.
            sea_limits: None, or the SEA ``SeaLimits`` applied to the
                orthogonal impedance (``orthogonal_law="sea"``).
            neighbour_guard: None, or the guard's parameters
                (``msea_drake.core.neighbour_guard``; MSEA's, module doc);
                its response time must be at least ``control_period_s``.
            press_limits_N: with a guard whose ``limit_press`` is on, per
                obstacle the press limit (N, finite, >= 0) on it while it
                touches and is not the critical one (``press_limit_N``:
                MSEA's eq. (20) bound); None: no press limit.
            kinetic_guard: None, or the Stage III kinetic guard's parameters
                (``msea_drake.core.kinetic_guard``; MSEA's, module doc).
            kinetic_energy_limit_J: E_SAFE (J), > 0: the arm's kinetic
                energy the guard allows in Stage III; needed with a guard.

        Raises:
            ValueError: a neighbour guard whose response time is shorter
                than the control period.
        """
        super().__init__()
        count = require_int_at_least("num_obstacles", num_obstacles, 1)
        self._count = count
        self._period_s = require_positive("control_period_s", control_period_s)
        self._control = control_plant
        plant = control_plant.plant
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()
        self._world = plant.world_frame()
        self._tcp = control_plant.tcp_frame
        # Per sensor geometry: (body frame B, the rows of [R_BG | p_BG]),
        # to map C_i from the geometry's frame into its body's.
        self._geometries = tuple(
            (
                plant.GetBodyByName(name, control_plant.robot_model).body_frame(),
                X_BG.GetAsMatrix34().tolist(),
                # The body's index: the closest points on one body share one
                # Jacobian call (module doc, Speed).
                int(plant.GetBodyByName(name, control_plant.robot_model).index()),
            )
            for name, X_BG in robot_geometries
        )
        self._num_joints = plant.num_velocities()
        self._limits = np.asarray(control_plant.torque_limits_N_m, dtype=float)
        self._negative_limits = -self._limits
        # Drake's (Eigen's) M test and inverse: inside the simulation they take
        # 6-10 us against numpy's 24-37 us (the plant's step evicts numpy's
        # wrappers from the caches); the core itself stays Drake-free.
        self._projector = ContactAxisProjector(
            self._limits, positive_definite_test=IsPositiveDefinite, inverse=inv
        )
        self._k = float(stiffness_N_per_m)
        self._b = float(damping_N_s_per_m)
        self._k_r = float(rotational_stiffness_N_m_per_rad)
        self._b_r = float(rotational_damping_N_m_s_per_rad)
        self._q0 = np.asarray(posture_position_rad, dtype=float)
        self._k_q = float(posture_stiffness_N_m_per_rad)
        self._b_q = float(posture_damping_N_m_s_per_rad)
        self._R_ref = RollPitchYaw(reference_orientation_rpy_rad).ToRotationMatrix().matrix()
        self._sea = sea_limits
        if neighbour_guard is not None and not neighbour_guard.enabled:
            neighbour_guard = None
        if neighbour_guard is not None and neighbour_guard.response_time_s < self._period_s:
            raise ValueError(
                f"neighbour_guard.response_time_s = {neighbour_guard.response_time_s!r} is not "
                f"allowed: it must be at least control_period_s = {self._period_s!r} (the "
                "one-tick damper is unstable below half a period)"
            )
        self._guard = neighbour_guard
        if kinetic_guard is not None and not kinetic_guard.enabled:
            kinetic_guard = None
        self._kinetic_guard = kinetic_guard
        self._kinetic_limit_J = None
        if kinetic_guard is not None:
            if kinetic_energy_limit_J is None:
                raise ValueError(
                    "kinetic_energy_limit_J = None is not allowed with a kinetic guard: it "
                    "must be E_SAFE > 0 (J)"
                )
            self._kinetic_limit_J = require_positive(
                "kinetic_energy_limit_J", kinetic_energy_limit_J
            )
        self._press_limits = None
        guarded = neighbour_guard is not None and neighbour_guard.limit_press
        if guarded and press_limits_N is not None:
            limits = tuple(float(limit) for limit in press_limits_N)
            if len(limits) != count or not all(0.0 <= limit < math.inf for limit in limits):
                raise ValueError(
                    f"press_limits_N = {press_limits_N!r} is not allowed: it must be {count} "
                    "finite forces >= 0 (one per obstacle)"
                )
            self._press_limits = limits
        n = self._num_joints

        self._state_port = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._reference_port = self.DeclareVectorInputPort("reference", 6)
        self._pairs_port = self.DeclareVectorInputPort("closest_pairs", CLOSEST_PAIR_SIZE * count)
        self._axis_state_port = self.DeclareVectorInputPort("axis_state", 4 * count)
        self._decision_port = self.DeclareVectorInputPort("decision", len(DECISION_FIELDS))
        self._force_port = self.DeclareVectorInputPort("axis_force_N", 1)
        self._applied_port = self.DeclareVectorInputPort("applied_axis_force_N", 1)

        self._tick = self.DeclareCacheEntry(
            "arm model and projection",
            ValueProducer(allocate=lambda: AbstractValue.Make(_Tick()), calc=self._calc_tick),
            prerequisites_of_calc={
                self.time_ticket(),
                self._state_port.ticket(),
                self._reference_port.ticket(),
                self._pairs_port.ticket(),
                self._axis_state_port.ticket(),
                # State outputs upstream (the FSM's decision, the held axis
                # force): they change only at the tick, so the whole tick,
                # all but the new F_u, is one Python call.
                self._decision_port.ticket(),
                self._applied_port.ticket(),
            },
        )
        tick_ticket = {self._tick.ticket()}
        self.DeclareVectorOutputPort(
            "contact_axes",
            AXIS_SIZE * count,
            lambda context, output: output.set_value(self._tick.Eval(context).rows),
            prerequisites_of_calc=tick_ticket,
        )
        self.DeclareVectorOutputPort(
            "approach_acceleration_m_per_s2",
            count,
            lambda context, output: output.set_value(self._tick.Eval(context).acceleration),
            prerequisites_of_calc=tick_ticket,
        )
        self.DeclareVectorOutputPort(
            "next_axis_state",
            4 * count,
            lambda context, output: output.set_value(self._tick.Eval(context).next_state),
            prerequisites_of_calc=tick_ticket,
        )
        self._command = self.DeclareCacheEntry(
            "joint torque command",
            ValueProducer(allocate=lambda: AbstractValue.Make(_Command()), calc=self._calc_command),
            prerequisites_of_calc={self._tick.ticket(), self._force_port.ticket()},
        )
        command_ticket = {self._command.ticket()}
        self.DeclareVectorOutputPort(
            "actuation",
            n,
            lambda context, output: output.set_value(self._command.Eval(context).torque),
            prerequisites_of_calc=command_ticket,
        )
        self.DeclareVectorOutputPort(
            "task_telemetry",
            len(TASK_TELEMETRY_FIELDS),
            lambda context, output: output.set_value(self._tick.Eval(context).telemetry),
            prerequisites_of_calc=tick_ticket,
        )
        # The latched fault flag (module doc): set by the tick's update, never
        # cleared during a run.
        self._fault_index = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period_s, 0.0, self._latch_fault)
        self.DeclareVectorOutputPort(
            "fault",
            1,
            self._calc_fault,
            prerequisites_of_calc={self.xd_ticket(), self._command.ticket()},
        )
        self._zero_joints = np.zeros(n)
        #: Diagnostics only: how often the model was evaluated.
        self.num_ticks_computed = 0

    @property
    def num_obstacles(self) -> int:
        """N."""
        return self._count

    def _calc_tick(self, context, value):
        self.num_ticks_computed += 1
        tick = value.get_mutable_value()
        x = self._state_port.Eval(context)
        reference = self._reference_port.Eval(context)
        held = self._axis_state_port.Eval(context)
        applied_N = self._applied_port.Eval(context).item(0)
        # Before anything reaches Drake (module doc: its AllFinite assertion
        # ends the process). One sum per input: NaN or an infinity anywhere
        # makes it non-finite (so does an overflowing sum: the safe side).
        if not math.isfinite(
            float(x.sum()) + float(reference.sum()) + float(held.sum()) + applied_N
        ):
            self._calc_fault_tick(context, x, reference, held, tick)
            return
        self._calc_law_tick(context, x, reference, held, applied_N, tick)
        # Finite inputs can still overflow (e.g. a 1e200 velocity in C(q, v) v).
        if not math.isfinite(
            float(tick.rows.sum())
            + float(tick.next_state.sum())
            + float(tick.acceleration.sum())
            + float(tick.telemetry.sum())
        ):
            self._calc_fault_tick(context, x, reference, held, tick)

    def _calc_fault_tick(self, context, x, reference, held, tick):
        """The safe action and finite outputs for a tick with bad input (module doc)."""
        plant = self._plant
        plant_context = self._plant_context
        n = self._num_joints
        count = self._count
        q = x[:n]
        tcp_position = [0.0, 0.0, 0.0]
        if math.isfinite(float(q.sum())):
            # Gravity needs q only: v is set to zero, never to the bad values.
            plant.SetPositionsAndVelocities(plant_context, np.concatenate((q, self._zero_joints)))
            gravity = plant.CalcGravityGeneralizedForces(plant_context)
            tick.safe_torque = np.minimum(np.maximum(-gravity, self._negative_limits), self._limits)
            tcp_position = self._tcp.CalcPoseInWorld(plant_context).translation().tolist()
        else:
            tick.safe_torque = self._zero_joints.copy()
        if not math.isfinite(float(tick.safe_torque.sum())):
            tick.safe_torque = self._zero_joints.copy()
        held = np.nan_to_num(held, nan=0.0, posinf=0.0, neginf=0.0)
        positions = held[:count].tolist()
        normals = held[count:].reshape(count, 3).tolist()
        cap_kg = self._projector.max_effective_mass_kg
        max_force_N = self._projector.non_finite_max_force_N
        rows = []
        for s_i in positions:
            # m_cap and v_u = 0 (the guards of an unusable projection), the
            # held position as both position and reference (no axis error).
            rows += (cap_kg, max_force_N, s_i, 0.0, s_i)
        index = self._decision_port.Eval(context)[_CRITICAL]
        row = int(index) if 0 <= index < count else 0
        reference_list = np.nan_to_num(reference[:3], nan=0.0, posinf=0.0, neginf=0.0).tolist()
        tick.fault = True
        tick.presses = None
        tick.rows = np.array(rows)
        tick.next_state = held.copy()
        tick.axis_jacobian = self._zero_joints
        tick.torque_without_axis_force = tick.safe_torque
        tick.gravity_torque = None
        tick.acceleration = np.zeros(count)
        tick.telemetry = np.array(
            tcp_position
            + reference_list
            + normals[row]
            + [0.0, 0.0, 0.0]
            + [cap_kg, max_force_N, 0.0, 0.0, float(row), 0.0, 0.0, 0.0]
        )

    def _calc_law_tick(self, context, x, reference, held, applied_N, tick):
        """The model, the projection and the torques of a tick with finite inputs."""
        plant = self._plant
        plant_context = self._plant_context
        n = self._num_joints
        count = self._count
        plant.SetPositionsAndVelocities(plant_context, x)
        q = x[:n]
        v = x[n:]
        mass_matrix = plant.CalcMassMatrix(plant_context)
        # M vdot + C v = tau_g + tau: compensate tau_g and C v.
        gravity = plant.CalcGravityGeneralizedForces(plant_context)
        base_torque = plant.CalcBiasTerm(plant_context) - gravity
        # [R | p] in one pybind call (translation() and rotation().matrix()
        # are three).
        pose = self._tcp.CalcPoseInWorld(plant_context).GetAsMatrix34()
        task_jacobian = plant.CalcJacobianSpatialVelocity(
            plant_context, JacobianWrtVariable.kV, self._tcp, _ORIGIN, self._world, self._world
        )
        # 3-vectors below are plain floats: inside the simulation each numpy
        # call on them costs 2-5 us, the float arithmetic a fraction of that.
        tcp_velocity = (task_jacobian @ v).tolist()  # [omega; v_TCP]
        reference_list = reference.tolist()
        tcp_position_list = pose[:, 3].tolist()
        error = [reference_list[i] - tcp_position_list[i] for i in range(3)]
        # Orientation error, small-angle form of R_ref R^T: 1/2 sum_i r_i x r_ref,i
        # = 1/2 vee(A - A^T), A = R_ref R^T (np.cross costs ~20 us a call).
        a = (self._R_ref @ pose[:, :3].T).tolist()
        k_r, b_r = self._k_r, self._b_r
        rotational_term = [
            k_r * 0.5 * (a[2][1] - a[1][2]) - b_r * tcp_velocity[0],
            k_r * 0.5 * (a[0][2] - a[2][0]) - b_r * tcp_velocity[1],
            k_r * 0.5 * (a[1][0] - a[0][1]) - b_r * tcp_velocity[2],
        ]

        pairs = self._pairs_port.Eval(context).reshape(count, CLOSEST_PAIR_SIZE)
        normals = pairs[:, _NORMAL : _NORMAL + 3]
        pair_rows = pairs.tolist()
        gaps = [pair[_GAP] for pair in pair_rows]
        # Plain floats: np.all costs ~10 us a tick here. False for NaN too.
        # A non-finite normal (NaN at an exact touch) is not trusted either.
        if not (
            all(abs(gap) >= _TRUSTED_GAP_M for gap in gaps) and math.isfinite(float(normals.sum()))
        ):
            trusted = np.array(
                [
                    abs(pair[_GAP]) >= _TRUSTED_GAP_M
                    and math.isfinite(sum(pair[_NORMAL : _NORMAL + 3]))
                    for pair in pair_rows
                ]
            )
            previous = held[count:].reshape(count, 3)
            # Before any trusted axis (a zero one) the sensor's, if finite.
            previous = np.where(
                (np.abs(previous).sum(axis=1) > 0.0)[:, np.newaxis], previous, normals
            )
            normals = np.where(trusted[:, np.newaxis], normals, previous)
            normals = np.nan_to_num(normals, nan=0.0)
        jacobians = np.empty((count, 3, n))
        geometries = self._geometries
        num_geometries = len(geometries)
        # Per body: its frame, the obstacles whose closest point lies on it
        # and those points in the body's frame.
        bodies = {}
        for i, pair in enumerate(pair_rows):
            index = pair[_GEOMETRY_INDEX]
            if 0 <= index < num_geometries:
                body_frame, X_BG, body = geometries[int(index)]
                x, y, z = pair[_POINT_IN_GEOMETRY : _POINT_IN_GEOMETRY + 3]
                # p_B = R_BG p_G + p_BG in floats (rows of [R_BG | p_BG]).
                p_B = [r[0] * x + r[1] * y + r[2] * z + r[3] for r in X_BG]
                if math.isfinite(p_B[0] + p_B[1] + p_B[2]):
                    group = bodies.get(body)
                    if group is None:
                        bodies[body] = (body_frame, [i], [p_B])
                    else:
                        group[1].append(i)
                        group[2].append(p_B)
                    continue
            # No closest robot point (never expected; a non-finite one must
            # not reach Drake's Jacobian): the TCP.
            jacobians[i] = task_jacobian[3:]
        world = self._world
        for body_frame, obstacles, points in bodies.values():
            # One call for every point on the body: Drake computes each
            # point's rows exactly as for that point alone (3 k x n).
            stacked = plant.CalcJacobianTranslationalVelocity(
                plant_context,
                JacobianWrtVariable.kV,
                body_frame,
                np.array(points).T,
                world,
                world,
            )
            if len(obstacles) == 1:
                jacobians[obstacles[0]] = stacked
            else:
                jacobians[obstacles] = stacked.reshape(len(obstacles), 3, n)
        posture = self._k_q * (self._q0 - q) - self._b_q * v
        projection = project_axes(
            self._projector, jacobians, task_jacobian, mass_matrix, v, normals, posture
        )
        masses = projection.effective_masses_kg.tolist()
        max_forces = projection.max_forces_N.tolist()
        velocities = projection.velocities_m_per_s.tolist()
        normal_rows = normals.tolist()
        period_s = self._period_s
        held_positions = held[:count].tolist()
        positions = [s + period_s * v_u for s, v_u in zip(held_positions, velocities, strict=True)]
        axis_errors = [n[0] * error[0] + n[1] * error[1] + n[2] * error[2] for n in normal_rows]
        rows = []
        for i in range(count):
            rows += (masses[i], max_forces[i], positions[i], velocities[i])
            rows.append(positions[i] + axis_errors[i])
        # Along the FSM's critical axis: everything but the law's new F_u.
        decision = self._decision_port.Eval(context)
        index = decision[_CRITICAL]
        row = int(index) if 0 <= index < count else 0
        u = normal_rows[row]
        velocity = tcp_velocity[3:]
        stiffness, damping = self._orthogonal_gains(error, velocity, u, masses[row])
        nominal = [
            stiffness * error[i] + damping * (reference_list[3 + i] - velocity[i]) for i in range(3)
        ]
        along_u = u[0] * nominal[0] + u[1] * nominal[1] + u[2] * nominal[2]
        wrench = np.array(rotational_term + [nominal[i] - along_u * u[i] for i in range(3)])
        other = wrench @ task_jacobian + projection.null_space_torque_N_m
        axis_jacobian = projection.axis_jacobians[row]
        # Decouple: no acceleration of C along u but the law's (module doc):
        # tau = other + (F_u - w m_u J_u M^-1 other) J_u^T + bias - gravity.
        along_N = masses[row] * float(projection.mobilities[row] @ other)
        # The neighbour guard (MSEA; msea_drake.core.neighbour_guard): a
        # damper on the approach towards every other obstacle in reach,
        # applied after the decoupling so that it is not cancelled along u.
        guard_torque = None
        guard_force_N = 0.0
        guard = self._guard
        presses = []
        if guard is not None and decision[_STAGE] >= _GUARDED_FROM:
            press_limits = self._press_limits
            for i in range(count):
                if i == row:
                    continue
                force_i = neighbour_guard_force_N(
                    gaps[i], velocities[i], masses[i], max_forces[i], guard
                )
                if force_i > 0.0:
                    term = force_i * projection.axis_jacobians[i]
                    guard_torque = term if guard_torque is None else guard_torque + term
                    guard_force_N += force_i
                if press_limits is not None and gaps[i] <= guard.touch_gap_m:
                    # Touching: its press is capped once F_u is known
                    # (_calc_command; msea_drake.core.neighbour_guard).
                    presses.append(
                        (
                            gaps[i],
                            masses[i],
                            projection.mobilities[i],
                            projection.axis_jacobians[i],
                            press_limits[i],
                        )
                    )
        if decision[_STAGE] == _AT_CONTACT:
            # At rest in contact there is no acceleration to cancel: the
            # term would only add a static force on the person (module doc).
            speed = math.sqrt(velocity[0] ** 2 + velocity[1] ** 2 + velocity[2] ** 2)
            if speed < _REST_SPEED_M_PER_S:
                along_N *= speed / _REST_SPEED_M_PER_S
        # The kinetic guard (MSEA; msea_drake.core.kinetic_guard): in Stage III,
        # tau = -beta M qdot while T = 1/2 qdot^T M qdot > E_SAFE. T is only
        # computed there (the guard and the Stage III metric read it).
        kinetic_J = 0.0
        guard_rate = 0.0
        if decision[_STAGE] == _AT_CONTACT:
            momentum = mass_matrix @ v
            kinetic_J = 0.5 * float(v @ momentum)
            kinetic_guard = self._kinetic_guard
            if kinetic_guard is not None:
                guard_rate = guard_rate_per_s(
                    kinetic_J, self._kinetic_limit_J, kinetic_guard.response_time_s, period_s
                )
        tick.fault = False
        tick.gravity_torque = gravity
        tick.safe_torque = None
        tick.rows = np.array(rows)
        tick.next_state = np.array(positions + [c for n in normal_rows for c in n])
        tick.axis_jacobian = axis_jacobian
        tick.torque_without_axis_force = other - along_N * axis_jacobian + base_torque
        tick.base_torque = base_torque
        tick.presses = presses or None
        if guard_torque is not None:
            tick.torque_without_axis_force -= guard_torque
        if guard_rate > 0.0:
            tick.torque_without_axis_force -= guard_rate * momentum
        # m_u is 0 only if J_u M^-1 J_u^T overflowed: a float division must
        # not raise there (numpy's gave inf).
        tick.acceleration = np.array(
            [
                (n[0] * u[0] + n[1] * u[1] + n[2] * u[2])
                * (applied_N / mass if mass > 0.0 else 0.0)
                for n, mass in zip(normal_rows, masses, strict=True)
            ]
        )
        tick.telemetry = np.array(
            tcp_position_list
            + reference_list[:3]
            + u
            + [
                c if math.isfinite(c) else 0.0
                for c in pair_rows[row][_ROBOT_POINT : _ROBOT_POINT + 3]
            ]
            + [masses[row], max_forces[row], velocities[row], axis_errors[row], float(row)]
            + [guard_force_N, kinetic_J if math.isfinite(kinetic_J) else 0.0, guard_rate]
        )

    def _orthogonal_gains(self, error, velocity, u, mass_kg) -> tuple[float, float]:
        """(k, b) orthogonal to u: nominal, or SEA-limited on the task energy.

        Args:
            error: p_ref - p_TCP (m, 3 floats).
            velocity: the TCP's velocity (m/s, 3 floats).
            u: the critical axis (unit, 3 floats).
            mass_kg: m_u along it (kg).
        """
        if self._sea is None:
            return self._k, self._b
        error_m = _orthogonal_norm(error, u)
        speed = _orthogonal_norm(velocity, u)
        stiffness = laws.energy_limited_stiffness_N_per_m(
            min(self._k, self._sea.stiffness_N_per_m),
            self._sea.energy_limit_J,
            mass_kg,
            error_m,
            speed,
        )
        damping = laws.power_limited_damping_N_s_per_m(
            mass_kg,
            stiffness,
            self._sea.power_limit_W,
            error_m,
            speed,
            mass_kg / self._period_s,
        )
        return stiffness, min(damping, self._b) if stiffness > 0.0 else damping

    def _calc_command(self, context, value):
        command = value.get_mutable_value()
        tick = self._tick.Eval(context)
        if tick.fault:
            command.torque = tick.safe_torque
            command.fault = True
            return
        force_u = self._force_port.Eval(context).item(0)
        torque = tick.torque_without_axis_force + force_u * tick.axis_jacobian
        if tick.presses is not None:
            torque = self._limit_presses(torque, tick)
        command.fault = not math.isfinite(float(torque.sum()))  # NaN F_u, or an overflow
        if command.fault:
            # The safe action (module doc); q was finite, so tau_g is too.
            torque = -tick.gravity_torque
        # Two ufuncs instead of np.clip: its Python wrapper cost 15 us a tick
        # in the simulation (line-profiled), the pair ~4 us.
        command.torque = np.minimum(np.maximum(torque, self._negative_limits), self._limits)

    def _limit_presses(self, torque: np.ndarray, tick: _Tick) -> np.ndarray:
        """The press limit on every touching non-critical part (neighbour_guard doc)."""
        guard = self._guard
        net = torque - tick.base_torque
        for gap_m, mass, mobility, jacobian, limit_N in tick.presses:
            excess = press_excess_N(gap_m, mass * float(mobility @ net), limit_N, guard)
            if excess > 0.0:
                # Both changed alike (torque itself: no rounding where no cap acts).
                net = net - excess * jacobian
                torque = torque - excess * jacobian
        return torque

    def fault_latched(self, root_context) -> bool:
        """Whether the fault flag is latched in a Context (as of its last update).

        Reads the state only, so unlike the ``fault`` output it never
        evaluates this tick (nor, through ``axis_force_N``, the stack's).

        Args:
            root_context: a Context of the diagram that contains this system.
        """
        context = self.GetMyContextFromRoot(root_context)
        return bool(context.get_discrete_state(self._fault_index).GetAtIndex(0) > 0.5)

    def _calc_fault(self, context, output):
        latched = context.get_discrete_state(self._fault_index).GetAtIndex(0)
        output.SetAtIndex(0, 1.0 if latched or self._command.Eval(context).fault else 0.0)

    def _latch_fault(self, context, discrete_state):
        # Latch (module doc): set once, never cleared within a run.
        if self._command.Eval(context).fault:
            discrete_state.get_mutable_vector(self._fault_index).SetAtIndex(0, 1.0)
