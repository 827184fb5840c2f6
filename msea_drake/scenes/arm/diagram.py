"""Builds the 7-DOF arm diagram: Panda, human hand and forearm, MSEA along u.

``build_arm_diagram(scenario, MSEA)`` adds the arm scene
(``msea_drake.scenes.arm.world``), the TCP's Cartesian reference (C++
``Sine``), the arm's side of the ``Scene`` protocol (:class:`ArmMseaScene`,
around one :class:`~msea_drake.systems.arm_task_controller.ArmTaskController`)
and the unchanged MSEA stack (``add_msea_stack``)::

    human paths -> plant (Panda + hand + forearm + table) -> SceneGraph
    SceneGraph -> RangeSensor (per obstacle: d, u, witness points)
               -> PerceptionEstimator -> StageFsm (eq. 7 per obstacle)
    plant state, reference, u, witness points -> ArmTaskController
               -> contact axes (m_u, F_m,u, s, v_u, s + u.e) -> StageFsm,
                  TankImpedanceController -> F_u
    F_u, critical obstacle -> ArmTaskController -> joint torques -> plant

IC, SEA, SSM, PFL and MSEA use the identical diagram; only the law along u
differs (and, for SEA with ``task.orthogonal_law = "sea"``, its energy and
power limits on the orthogonal impedance; for SSM, the TCP reference, which
``TimeScaledReference`` replays at the S_p-allowed path rate). One controller tick per plant step:
every logger reads a state output, a C++ system of the plant state, or,
for the plant's contact forces (which depend on the actuation), a
ZeroOrderHold.
"""

import dataclasses
import time

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    LogVectorOutput,
    MatrixGain,
    Multiplexer,
    VectorLogSink,
    ZeroOrderHold,
)

from msea_drake.controllers.registry import controller_spec
from msea_drake.core.ssm import PathTimeScaling
from msea_drake.diagrams.msea_stack import (
    MseaStack,
    add_msea_stack,
    add_scenario_range_sensor,
    input_fault_counts,
)
from msea_drake.diagrams.run import align_latched, finish_recording, start_run
from msea_drake.diagrams.sources import add_sinusoid_state
from msea_drake.scenes.arm.scenario import ArmScenario, CartesianReference
from msea_drake.scenes.arm.scene_config import scene_config, tcp_inverse_kinematics
from msea_drake.scenes.arm.world import (
    ArmScene,
    add_arm_scene,
    make_arm_control_plant,
)
from msea_drake.systems.arm_task_controller import TASK_TELEMETRY_FIELDS, ArmTaskController
from msea_drake.systems.controller import TELEMETRY_FIELDS
from msea_drake.systems.stage_fsm import METRIC_FIELDS
from msea_drake.systems.time_scaled_reference import TIME_SCALING_FIELDS, TimeScaledReference

#: Knot spacing (s) of a held reference's cubic Hermite trajectory: exact
#: value and slope at every knot, a 0.15 m, 3.5 rad/s sinusoid within
#: h^4 a w^4 / 384 ~ 6e-14 m between them.
HELD_REFERENCE_KNOT_S = 1e-3


def add_cartesian_reference(builder: DiagramBuilder, reference: CartesianReference):
    """[p_ref, dp_ref/dt] (6) from C++ systems (``diagrams.sources``).

    The sinusoids of C++ ``Sine``; with ``reference.hold_after_s`` a C++
    ``TrajectorySource`` of the same reference, sampled as a cubic Hermite
    spline (value and velocity at every ``HELD_REFERENCE_KNOT_S``) up to the
    hold and constant after it.
    """
    if reference.hold_after_s is not None:
        from pydrake.systems.primitives import TrajectorySource
        from pydrake.trajectories import PiecewisePolynomial

        hold_s = reference.hold_after_s
        count = max(2, int(np.ceil(hold_s / HELD_REFERENCE_KNOT_S)) + 1)
        times = [*np.linspace(0.0, hold_s, count), hold_s + 1e3]
        positions = np.array([reference.position_m(time_s) for time_s in times]).T
        # At rest from the hold knot on (velocity_m_per_s(t_h) = 0): the last
        # segment before it takes a velocity step, if any, within one knot.
        velocities = np.array([reference.velocity_m_per_s(time_s) for time_s in times]).T
        trajectory = PiecewisePolynomial.CubicHermite(times, positions, velocities)
        source = builder.AddNamedSystem(
            "tcp_reference", TrajectorySource(trajectory, output_derivative_order=1)
        )
        return source.get_output_port()
    return add_sinusoid_state(
        builder,
        "tcp_reference",
        reference.amplitude_m,
        reference.angular_frequency_rad_per_s,
        reference.phase_rad,
        offset=reference.center_m,
    ).get_output_port()


class ArmMseaScene:
    """The arm scene as a scene of the MSEA stack (``msea_drake.diagrams.msea_stack``).

    Construction adds the TCP reference, the robot-only control plant's
    :class:`ArmTaskController` and its ZeroOrderHold (the axis positions s_i)
    and wires the plant to it; the hooks then wire it to the stack.

    Attributes:
        arm: the ArmScene (plant, obstacles, ...).
        task: the ArmTaskController.
        reference_output_port: [p_ref, dp_ref/dt] (6).
        human_contact_forces_output_port: the contact force on each obstacle
            (3 N), unsampled (it depends on the actuation: log it through a
            ZeroOrderHold).
        plus the ``Scene`` attributes.
    """

    def __init__(
        self,
        builder: DiagramBuilder,
        arm: ArmScene,
        scenario: ArmScenario,
        sea: bool,
        wrap_system=None,
        time_scaled: bool = False,
    ):
        self.arm = arm
        self.plant = arm.plant
        self.scene_graph = arm.scene_graph
        self.robot_model = arm.robot_model
        self.robot_actuation_input_port = arm.robot_actuation_input_port
        self.robot_state_output_port = arm.robot_state_output_port
        self.contact_results_output_port = arm.contact_results_output_port
        self.robot_geometry_ids = arm.robot_geometry_ids
        self.obstacles = arm.obstacles
        # Read by add_range_sensor (None: every pair queried one by one).
        self.sensor_broadphase_distance_m = arm.sensor_broadphase_distance_m
        period_s = scenario.robot.control_period_s
        count = len(arm.obstacles)
        self.control = make_arm_control_plant(scenario.robot.model_config())
        inspector = arm.scene_graph.model_inspector()
        # In the order the range sensor counts them (it is built from
        # ``robot_geometry_ids``; add_contact_axes checks it).
        geometries = [
            (
                arm.plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id)).name(),
                inspector.GetPoseInFrame(geometry_id),
            )
            for geometry_id in arm.robot_geometry_ids
        ]
        task = scenario.task
        # SSM replays the reference at the S_p-allowed path rate (its inputs
        # are wired to the stack by ``connect_time_scaling``); the other
        # controllers track the C++ sinusoid.
        self.time_scaled_reference = None
        if time_scaled:
            self.time_scaled_reference = builder.AddNamedSystem(
                "time_scaled_reference",
                TimeScaledReference(
                    scenario.reference,
                    PathTimeScaling(scenario.ssm.params(), scenario.ssm.path()),
                    scenario.estimator,
                    count,
                ),
            )
            self.reference_output_port = self.time_scaled_reference.GetOutputPort("reference")
        else:
            self.reference_output_port = add_cartesian_reference(builder, scenario.reference)
        task_controller = ArmTaskController(
            self.control,
            geometries,
            count,
            control_period_s=period_s,
            stiffness_N_per_m=task.stiffness_N_per_m,
            damping_N_s_per_m=task.damping_N_s_per_m,
            rotational_stiffness_N_m_per_rad=task.rotational_stiffness_N_m_per_rad,
            rotational_damping_N_m_s_per_rad=task.rotational_damping_N_m_s_per_rad,
            posture_position_rad=arm.plant.GetDefaultPositions(arm.robot_model),
            posture_stiffness_N_m_per_rad=task.posture_stiffness_N_m_per_rad,
            posture_damping_N_m_s_per_rad=task.posture_damping_N_m_s_per_rad,
            reference_orientation_rpy_rad=scenario.reference.orientation_rpy_rad,
            sea_limits=scenario.sea if sea and task.orthogonal_law == "sea" else None,
        )
        wrap = wrap_system or (lambda system: system)
        self.task = builder.AddNamedSystem("arm_task_controller", wrap(task_controller))
        builder.Connect(arm.robot_state_output_port, self.task.GetInputPort("robot_state"))
        builder.Connect(self.reference_output_port, self.task.GetInputPort("reference"))
        self.human_contact_forces_output_port = add_human_contact_forces(builder, arm)
        # The force on the robot from all obstacles, in world (C++: no Python
        # call per tick; the FSM takes its norm). The sign flip of the
        # reaction does not change the norm.
        total = builder.AddNamedSystem(
            "human_contact_force_sum", MatrixGain(np.hstack([np.eye(3)] * count))
        )
        builder.Connect(self.human_contact_forces_output_port, total.get_input_port())
        hold = builder.AddNamedSystem("axis_state_hold", ZeroOrderHold(period_s, 4 * count))
        builder.Connect(self.task.GetOutputPort("next_axis_state"), hold.get_input_port())
        builder.Connect(hold.get_output_port(), self.task.GetInputPort("axis_state"))
        self._axis_state_hold = hold
        self.interaction_force_output_port = total.get_output_port()

    def connect_time_scaling(self, builder: DiagramBuilder, stack: MseaStack) -> None:
        """Wires the time-scaled reference (SSM) to the estimates and the axes."""
        if self.time_scaled_reference is None:
            return
        reference = self.time_scaled_reference
        builder.Connect(
            stack.estimator.GetOutputPort("estimate"), reference.GetInputPort("perception")
        )
        builder.Connect(
            self._axis_state_hold.get_output_port(), reference.GetInputPort("axis_state")
        )
        builder.Connect(stack.contact_axes_output_port, reference.GetInputPort("contact_axes"))

    def set_initial_state(self, root_context) -> None:
        """The arm scene's initial state (robot at rest on its reference)."""
        self.arm.set_initial_state(root_context)

    def add_contact_axes(self, builder: DiagramBuilder, range_sensor):
        """The sensor's closest pairs (normals, witness points) into the projection."""
        if tuple(range_sensor.robot_geometry_ids) != tuple(self.robot_geometry_ids):
            raise ValueError(
                "range_sensor.robot_geometry_ids is not allowed: it must be the scene's "
                "robot_geometry_ids in the same order (the projection maps the sensor's "
                "geometry index to a body)"
            )
        builder.Connect(
            range_sensor.GetOutputPort("closest_pairs"), self.task.GetInputPort("closest_pairs")
        )
        return self.task.GetOutputPort("contact_axes")

    def add_approach_acceleration(self, builder: DiagramBuilder, controller):
        """(u_i . u_c) F_u / m_u,i from the held axis force."""
        builder.Connect(
            controller.GetOutputPort("applied_force_N"),
            self.task.GetInputPort("applied_axis_force_N"),
        )
        return self.task.GetOutputPort("approach_acceleration_m_per_s2")

    def connect_actuation(self, builder: DiagramBuilder, controller, fsm) -> None:
        """F_u and the FSM's critical obstacle -> joint torques -> the plant."""
        builder.Connect(controller.GetOutputPort("force_N"), self.task.GetInputPort("axis_force_N"))
        builder.Connect(fsm.GetOutputPort("decision"), self.task.GetInputPort("decision"))
        builder.Connect(
            add_joint_damping_compensation(
                builder,
                self.control,
                self.robot_state_output_port,
                self.task.GetOutputPort("actuation"),
            ),
            self.robot_actuation_input_port,
        )


def add_human_contact_forces(builder: DiagramBuilder, arm: ArmScene):
    """The robot's contact force on each part (3 N each, world): the output port.

    Without person-table contact (the default) a part touches only the
    robot (the person's parts do not collide with each other), so the
    plant's generalized contact force on the part's world x/y/z joints is
    the robot's force on it: C++ systems, no Python call per tick. With
    ``human_table_contact`` the table's support of a resting part would be
    counted too, so the ContactResults are attributed per robot-part pair
    (:class:`msea_drake.systems.contact_forces.RobotContactForces`): this
    force is the logged "contact force on the human" and, summed, the
    StageFsm's F_I.

    Args:
        builder: the builder holding the scene.
        arm: the ArmScene.

    Returns:
        The (3 x parts) output port (unsampled: it depends on the actuation).
    """
    count = len(arm.obstacles)
    if arm.human_table_contact:
        from msea_drake.systems.contact_forces import RobotContactForces

        forces = builder.AddNamedSystem(
            "human_contact_forces",
            RobotContactForces(
                arm.plant,
                arm.scene_graph.model_inspector(),
                arm.robot_geometry_ids,
                [obstacle.body.index() for obstacle in arm.obstacles],
                [geometry for obstacle in arm.obstacles for geometry in obstacle.geometry_ids],
            ),
        )
        builder.Connect(arm.contact_results_output_port, forces.get_input_port())
        return forces.get_output_port()
    forces = builder.AddNamedSystem("human_contact_forces", Multiplexer([3] * count))
    for index, obstacle in enumerate(arm.obstacles):
        builder.Connect(
            arm.plant.get_generalized_contact_forces_output_port(obstacle.model_instance),
            forces.get_input_port(index),
        )
    return forces.get_output_port()


def add_joint_damping_compensation(builder: DiagramBuilder, control, state_port, torque_port):
    """tau = tau_ctrl + D v: cancels the model's own viscous joint damping.

    A model may declare viscous joint damping D (URDF ``<dynamics
    damping>``; a shipped 7-joint arm has 2-10 N m s/rad), which the plant applies.
    The arm's task law has no term for it, and uncompensated it holds the
    TCP back by 0.2 m on the default sweep; a real arm's controller
    compensates its identified friction, and so does this feedforward (C++
    systems, no Python call per tick). Compensating exactly the plant's D
    leaves the closed loop as passive as on an undamped arm: it adds back
    only what the model's damping takes out. Without damping in the model
    the port is returned unchanged.

    Args:
        builder: the builder.
        control: the ``ArmControlPlant`` (its ``info`` has D).
        state_port: the arm's [q, v] (2n) output port.
        torque_port: the controller's joint torques (n) (N m).

    Returns:
        The output port to connect to the plant's actuation input.
    """
    damping = control.info.joint_damping_N_m_s_per_rad
    if not np.any(damping):
        return torque_port
    joints = damping.size
    gain = builder.AddNamedSystem(
        "joint_damping_compensation",
        MatrixGain(np.hstack((np.zeros((joints, joints)), np.diag(damping)))),
    )
    adder = builder.AddNamedSystem("actuation_with_damping_compensation", Adder(2, joints))
    builder.Connect(state_port, gain.get_input_port())
    builder.Connect(torque_port, adder.get_input_port(0))
    builder.Connect(gain.get_output_port(), adder.get_input_port(1))
    return adder.get_output_port()


@dataclasses.dataclass
class ArmDiagram:
    """A built arm diagram and its handles.

    Attributes:
        diagram: the Diagram.
        scenario: the ArmScenario.
        controller_name: one of ``ARM_CONTROLLER_NAMES`` (the controller
            table, ``msea_drake.controllers.registry``).
        scene: the ArmMseaScene.
        stack: the MSEA stack's handles.
        loggers: VectorLogSinks by name.
        visualizer: the MeshcatVisualizer or None.
        meshcat: the Meshcat or None.
    """

    diagram: Diagram
    scenario: ArmScenario
    controller_name: str
    scene: ArmMseaScene
    stack: MseaStack
    loggers: dict[str, VectorLogSink]
    visualizer: object | None = None
    meshcat: object | None = None


def build_arm_diagram(
    scenario: ArmScenario,
    controller_name: str,
    *,
    contact_model: str | None = None,
    meshcat=None,
    wrap_system=None,
) -> ArmDiagram:
    """Builds the arm diagram for one controller.

    Args:
        scenario: the arm experiment.
        controller_name: one of ``ARM_CONTROLLER_NAMES`` (IC, SEA, SSM,
            PFL, MSEA).
        contact_model: overrides ``scenario.scene.contact_model``.
        meshcat: optional Meshcat (robot, human, contact forces).
        wrap_system: None, or ``wrap_system(system) -> system`` applied to
            the ArmTaskController and the stack's systems (the speed
            benchmark's Python floor, ``msea_drake.diagrams.floor``).

    Returns:
        The diagram and its handles.
    """
    spec = controller_spec(controller_name)
    period_s = scenario.robot.control_period_s
    builder = DiagramBuilder()
    arm = add_arm_scene(builder, scene_config(scenario, contact_model))
    scene = ArmMseaScene(
        builder,
        arm,
        scenario,
        sea="orthogonal_damping" in spec.uses,
        wrap_system=wrap_system,
        time_scaled="path_time_scaling" in spec.uses,
    )
    # PFL's cap reads the body region of the obstacle in reach: the built
    # scene's regions, in its obstacle order (the stack's).
    stack_config = scenario.stack_config(
        body_regions=tuple(obstacle.body_region for obstacle in arm.obstacles)
    )
    stack = add_msea_stack(builder, scene, stack_config, controller_name, wrap_system=wrap_system)
    scene.connect_time_scaling(builder, stack)
    count = len(arm.obstacles)
    # The contact forces depend on the actuation: a hold keeps their logger
    # from re-evaluating the controller (one tick per plant step).
    force_hold = builder.AddNamedSystem(
        "human_contact_force_hold", ZeroOrderHold(period_s, 3 * count)
    )
    builder.Connect(scene.human_contact_forces_output_port, force_hold.get_input_port())
    ports = {
        "robot_state": scene.robot_state_output_port,
        "task": scene.task.GetOutputPort("task_telemetry"),
        "telemetry": stack.controller.GetOutputPort("telemetry"),
        "decision": stack.fsm.GetOutputPort("decision"),
        "human_forces": force_hold.get_output_port(),
        "contact_axes": stack.contact_axes_output_port,
        "axis_state": scene.task.GetOutputPort("next_axis_state"),
    }
    loggers = {}
    if scene.time_scaled_reference is not None:
        ports["time_scaling"] = scene.time_scaled_reference.GetOutputPort("time_scaling")
    for name, port in ports.items():
        loggers[name] = LogVectorOutput(port, builder, period_s)
        loggers[name].set_name(f"log_{name}")
    for index, obstacle in enumerate(arm.obstacles):
        loggers[f"obstacle_{index}"] = LogVectorOutput(
            obstacle.state_output_port, builder, period_s
        )
    # Every model's state (C++ port): to re-pose the scene after the run.
    loggers["plant_state"] = LogVectorOutput(arm.plant.get_state_output_port(), builder, period_s)
    visualizer = None
    if meshcat is not None:
        # Robot, person, contact arrows, bubbles, legend and the camera that
        # frames them (msea_drake/scenes/arm/visualization.py).
        from msea_drake.scenes.arm.visualization import add_arm_visualization

        visualizer, _, _ = add_arm_visualization(
            builder,
            scenario,
            scene_config(scenario, contact_model),
            arm,
            stack,
            scene.task,
            meshcat,
        )
    diagram = builder.Build()
    diagram.set_name(f"arm_{controller_name.lower()}")
    return ArmDiagram(
        diagram, scenario, controller_name, scene, stack, loggers, visualizer, meshcat
    )


@dataclasses.dataclass
class ArmRunLog:
    """Logged signals of one arm run, one column per control tick.

    Attributes:
        controller_name: one of ``ARM_CONTROLLER_NAMES`` (the controller
            table, ``msea_drake.controllers.registry``).
        time_s: tick times (s).
        robot_position_rad: q (n, T).
        task: ``TASK_TELEMETRY_FIELDS`` -> (T,), along the critical axis of
            each tick.
        telemetry: the stack controller's ``TELEMETRY_FIELDS`` -> (T,),
            re-timed onto the tick that computed them.
        metric: the critical obstacle's ``METRIC_FIELDS`` -> (T,).
        stage: the FSM's stage (T,).
        human_forces_N: contact force on each obstacle (N, 3, T), world.
        obstacle_positions_m: each obstacle's centre (N, 3, T).
        obstacle_velocities_m_per_s: each obstacle's velocity (N, 3, T).
        plant_state: the whole plant's state (every model) (T columns).
        contact_axes: every obstacle's ``AXIS_FIELDS`` row (N, 5, T).
        axes: every obstacle's u (N, 3, T).
        fault_latched: the ArmTaskController's fault flag at the end of the
            run: a non-finite input made it command its safe action.
        input_faults: the stack's counts of measurements and inputs out of
            range (``msea_drake.diagrams.msea_stack.input_fault_counts``).
        obstacle_names: the obstacles' names.
        wall_time_s: the simulation's wall time (s).
        ticks: controller ticks computed in the run.
        steps: plant steps in the run.
        nominal_reference_m: p_ref(t) of the scenario's reference (3, T),
            the path every controller is judged against (SSM tracks it
            time-scaled, ``task``'s reference_* is the scaled one).
        time_scaling: SSM's ``TIME_SCALING_FIELDS`` -> (T,) (sigma, r,
            v_allowed, v_h), re-timed onto the tick that computed them;
            None for the other controllers.
    """

    controller_name: str
    time_s: np.ndarray
    robot_position_rad: np.ndarray
    task: dict
    telemetry: dict
    metric: dict
    stage: np.ndarray
    human_forces_N: np.ndarray
    obstacle_positions_m: np.ndarray
    obstacle_velocities_m_per_s: np.ndarray
    plant_state: np.ndarray
    contact_axes: np.ndarray
    axes: np.ndarray
    fault_latched: bool
    obstacle_names: tuple
    wall_time_s: float
    ticks: int
    steps: int
    nominal_reference_m: np.ndarray | None = None
    time_scaling: dict | None = None
    input_faults: dict = dataclasses.field(default_factory=dict)

    @property
    def tcp_error_m(self) -> np.ndarray:
        """|p_ref(t) - p_TCP| (T,) (m), against the nominal reference.

        For SSM the reference it tracks is time-scaled; the time it loses
        counts as tracking error. Without ``nominal_reference_m``: the
        reference the task controller was given.
        """
        tcp = np.array([self.task[f"tcp_{axis}_m"] for axis in "xyz"])
        reference = self.nominal_reference_m
        if reference is None:
            reference = np.array([self.task[f"reference_{axis}_m"] for axis in "xyz"])
        return np.linalg.norm(reference - tcp, axis=0)

    @property
    def contact_force_N(self) -> np.ndarray:
        """|sum of the contact forces on the human| (T,) (N)."""
        return np.linalg.norm(self.human_forces_N.sum(axis=0), axis=0)


def simulate_arm(
    built: ArmDiagram,
    *,
    seed: int | None = None,
    duration_s: float | None = None,
    record: bool = False,
    probe=None,
    probe_window_s: tuple[float, float] = (0.0, 0.0),
) -> ArmRunLog:
    """Runs a built arm diagram from its initial state.

    Args:
        built: from :func:`build_arm_diagram`.
        seed: sensor seed (default: the scenario's).
        duration_s: simulated time (default: the scenario's).
        record: record a Meshcat animation (needs a Meshcat).
        probe: optional ``probe(root_context)``, called after every plant
            step within ``probe_window_s`` (for checks that need the
            Context, e.g. the ContactResults).
        probe_window_s: (start, end) times (s) of the probe.

    Returns:
        The logs.
    """
    scenario = built.scenario
    seed = scenario.seed if seed is None else seed
    duration_s = scenario.duration_s if duration_s is None else duration_s
    simulator = start_run(built, seed, record)
    context = simulator.get_mutable_context()
    controller = built.stack.controller
    ticks_before = controller.num_ticks_computed
    start = time.perf_counter()
    if probe is not None:
        period_s = scenario.robot.control_period_s
        first, last = probe_window_s
        simulator.AdvanceTo(first)
        step = round(first / period_s)
        while (step + 1) * period_s <= min(last, duration_s) + 1e-12:
            step += 1
            simulator.AdvanceTo(step * period_s)
            probe(context)
    simulator.AdvanceTo(duration_s)
    wall_time_s = time.perf_counter() - start
    finish_recording(built, record)
    ticks = controller.num_ticks_computed - ticks_before
    steps = round(duration_s / scenario.robot.control_period_s)
    return read_arm_logs(built, context, wall_time_s, ticks, steps)


def read_arm_logs(built: ArmDiagram, context, wall_time_s: float, ticks: int, steps: int):
    """Copies the loggers' data out of a Context into an ArmRunLog."""

    def data(name):
        log = built.loggers[name].FindLog(context)
        return log.sample_times().copy(), log.data().copy()

    time_s, robot = data("robot_state")
    _, task = data("task")
    _, telemetry = data("telemetry")
    telemetry = align_latched(telemetry, time_s)
    _, decision = data("decision")
    decision = align_latched(decision)
    _, forces = data("human_forces")
    forces = align_latched(forces)
    count = len(built.scene.obstacles)
    obstacle_states = np.array([data(f"obstacle_{i}")[1] for i in range(count)])
    _, plant_state = data("plant_state")
    _, axes_rows = data("contact_axes")
    _, axis_state = data("axis_state")
    time_scaling = None
    if "time_scaling" in built.loggers:
        _, scaling = data("time_scaling")
        scaling = align_latched(scaling)
        time_scaling = {name: scaling[i] for i, name in enumerate(TIME_SCALING_FIELDS)}
    reference = built.scenario.reference
    angle = (
        np.multiply.outer(reference.angular_frequency_rad_per_s, time_s)
        + np.asarray(reference.phase_rad)[:, np.newaxis]
    )
    nominal = np.asarray(reference.center_m)[:, np.newaxis] + np.asarray(reference.amplitude_m)[
        :, np.newaxis
    ] * np.sin(angle)
    return ArmRunLog(
        controller_name=built.controller_name,
        time_s=time_s,
        robot_position_rad=robot[: built.scene.control.info.num_joints],
        task={name: task[i] for i, name in enumerate(TASK_TELEMETRY_FIELDS)},
        telemetry={name: telemetry[i] for i, name in enumerate(TELEMETRY_FIELDS)},
        metric={name: decision[2 + i] for i, name in enumerate(METRIC_FIELDS)},
        stage=decision[0],
        human_forces_N=forces.reshape(count, 3, -1),
        obstacle_positions_m=obstacle_states[:, :3],
        obstacle_velocities_m_per_s=obstacle_states[:, 3:],
        plant_state=plant_state,
        contact_axes=axes_rows.reshape(count, 5, -1),
        axes=axis_state[count:].reshape(count, 3, -1),
        fault_latched=built.scene.task.fault_latched(context),
        input_faults=input_fault_counts(built.stack, context),
        obstacle_names=tuple(obstacle.name for obstacle in built.scene.obstacles),
        wall_time_s=wall_time_s,
        ticks=ticks,
        steps=steps,
        nominal_reference_m=nominal,
        time_scaling=time_scaling,
    )


@dataclasses.dataclass(frozen=True)
class ContactPair:
    """The closest robot/obstacle geometry pair at one instant, for the impact model.

    Attributes:
        obstacle_index: which obstacle.
        robot_geometry: the robot geometry's name.
        distance_m: their signed distance (m).
        normal_W: u, from the robot toward the obstacle.
        robot_radius_m: the robot capsule's radius (m); None when the robot
            geometry is not a capsule (a convex hull, a box).
        robot_on_cap: True if the robot's witness point is on a spherical cap.
        robot_axis_W: the robot capsule's axis (world), or None.
        obstacle_radius_m: the obstacle capsule's radius (m).
        obstacle_on_cap: True on the obstacle's cap.
        obstacle_axis_W: the obstacle capsule's axis (world).
        obstacle_modulus_Pa: the obstacle's hydroelastic modulus (Pa), or None.
        relative_velocity_W: the robot's witness point's velocity minus the
            obstacle's (m/s), world.
    """

    obstacle_index: int
    robot_geometry: str
    distance_m: float
    normal_W: np.ndarray
    robot_radius_m: float
    robot_on_cap: bool
    robot_axis_W: np.ndarray
    obstacle_radius_m: float
    obstacle_on_cap: bool
    obstacle_axis_W: np.ndarray
    obstacle_modulus_Pa: float | None
    relative_velocity_W: np.ndarray


@dataclasses.dataclass(frozen=True)
class AnalyticPair:
    """A SignedDistancePair's fields, computed without Drake's narrow phase.

    Attributes:
        id_A, id_B: the geometries.
        distance: signed distance (m).
        p_ACa, p_BCb: the witness points in each geometry's frame (m).
        nhat_BA_W: unit normal from B toward A, world.
    """

    id_A: object
    id_B: object
    distance: float
    p_ACa: np.ndarray
    p_BCb: np.ndarray
    nhat_BA_W: np.ndarray


def _segment(shape) -> tuple[float, float] | None:
    """(half length, radius) (m) of a capsule or a sphere (a capsule of length 0)."""
    from pydrake.geometry import Capsule, Sphere

    if isinstance(shape, Capsule):
        return 0.5 * shape.length(), shape.radius()
    if isinstance(shape, Sphere):
        return 0.0, shape.radius()
    return None


def analytic_capsule_pair(query, id_A, id_B) -> AnalyticPair | None:
    """The closest points of two capsules (or spheres) from their segments.

    The fallback for a pair whose narrow-phase query throws (FCL's GJK/EPA
    can, for two capsules within ~1e-14 m of touching: docs/reliability.md).
    A capsule is the set of points within its radius of its segment (its
    frame's z axis, length ``length()``), so the closest points of the two
    segments (``perception.geometry.segments_closest``) give the exact
    signed distance |P_B - P_A| - r_A - r_B and the normal along P_B - P_A.

    Returns:
        The pair, or None if either shape is neither a capsule nor a sphere.
    """
    from msea_drake.perception.geometry import segments_closest

    inspector = query.inspector()
    a = _segment(inspector.GetShape(id_A))
    b = _segment(inspector.GetShape(id_B))
    if a is None or b is None:
        return None
    X_WA = query.GetPoseInWorld(id_A)
    X_WB = query.GetPoseInWorld(id_B)
    axis_A = X_WA.rotation().col(2)
    axis_B = X_WB.rotation().col(2)
    on_A, on_B = segments_closest(
        X_WA.translation()[np.newaxis],
        axis_A[np.newaxis],
        a[0],
        X_WB.translation()[np.newaxis],
        axis_B[np.newaxis],
        b[0],
    )
    gap_W = on_B[0] - on_A[0]
    length = float(np.linalg.norm(gap_W))
    if length > 1e-12:
        normal_AB = gap_W / length
    else:
        # The segments cross: any direction normal to both is a normal.
        normal_AB = np.cross(axis_A, axis_B)
        if np.linalg.norm(normal_AB) < 1e-12:
            normal_AB = np.cross(axis_A, [1.0, 0.0, 0.0])
            if np.linalg.norm(normal_AB) < 1e-12:
                normal_AB = np.cross(axis_A, [0.0, 1.0, 0.0])
        normal_AB = normal_AB / np.linalg.norm(normal_AB)
    p_WCa = on_A[0] + a[1] * normal_AB
    p_WCb = on_B[0] - b[1] * normal_AB
    return AnalyticPair(
        id_A=id_A,
        id_B=id_B,
        distance=length - a[1] - b[1],
        p_ACa=X_WA.inverse() @ p_WCa,
        p_BCb=X_WB.inverse() @ p_WCb,
        nhat_BA_W=-normal_AB,
    )


def closest_geometry_pair(query, robot_ids, obstacle_ids):
    """The closest (robot, obstacle) pair, robot = A, over every combination.

    A pair whose narrow-phase query throws (``RuntimeError``) is computed
    from its segments instead (:func:`analytic_capsule_pair`), so the
    post-run analysis never ends on the same touching capsules the range
    sensor already survives; a non-capsule pair that throws is skipped.

    Returns:
        A SignedDistancePair (or :class:`AnalyticPair`) of least distance.

    Raises:
        RuntimeError: if no pair could be computed at all.
    """
    best = None
    for robot_id in robot_ids:
        for obstacle_id in obstacle_ids:
            try:
                pair = query.ComputeSignedDistancePairClosestPoints(robot_id, obstacle_id)
            except RuntimeError:
                pair = analytic_capsule_pair(query, robot_id, obstacle_id)
                if pair is None:
                    continue
            if best is None or pair.distance < best.distance:
                best = pair
    if best is None:
        raise RuntimeError("no robot-obstacle geometry pair could be queried")
    return best


def closest_contact_pair(built: ArmDiagram, plant_state: np.ndarray, obstacle_index: int):
    """Re-poses the scene at a logged plant state and finds the closest capsule pair.

    Args:
        built: the diagram the state was logged from.
        plant_state: one column of ``ArmRunLog.plant_state``.
        obstacle_index: the obstacle.

    Returns:
        A :class:`ContactPair`.
    """
    from pydrake.geometry import Capsule, Role

    arm = built.scene.arm
    plant = arm.plant
    context = built.diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    plant.SetPositionsAndVelocities(plant_context, plant_state)
    scene_graph = arm.scene_graph
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    inspector = query.inspector()
    obstacle = arm.obstacles[obstacle_index]
    best = closest_geometry_pair(query, arm.robot_geometry_ids, obstacle.geometry_ids)

    def capsule(geometry_id, point_G):
        """(radius, on a cap, axis) of a capsule; (None, False, None) for other shapes."""
        shape = inspector.GetShape(geometry_id)
        if not isinstance(shape, Capsule):
            return None, False, None
        axis_W = query.GetPoseInWorld(geometry_id).rotation().col(2)
        on_cap = abs(float(point_G[2])) > 0.5 * shape.length() + 1e-9
        return shape.radius(), on_cap, np.asarray(axis_W)

    robot_radius, robot_cap, robot_axis = capsule(best.id_A, best.p_ACa)
    obstacle_radius, obstacle_cap, obstacle_axis = capsule(best.id_B, best.p_BCb)
    properties = inspector.GetProperties(best.id_B, Role.kProximity)
    modulus = None
    if properties.HasProperty("hydroelastic", "hydroelastic_modulus"):
        modulus = float(properties.GetProperty("hydroelastic", "hydroelastic_modulus"))

    def point_velocity(geometry_id, point_W):
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id))
        velocity = body.EvalSpatialVelocityInWorld(plant_context)
        origin = body.EvalPoseInWorld(plant_context).translation()
        return velocity.translational() + np.cross(velocity.rotational(), point_W - origin)

    p_WCa = query.GetPoseInWorld(best.id_A) @ best.p_ACa
    p_WCb = query.GetPoseInWorld(best.id_B) @ best.p_BCb
    relative = point_velocity(best.id_A, p_WCa) - point_velocity(best.id_B, p_WCb)
    return ContactPair(
        obstacle_index=obstacle_index,
        robot_geometry=inspector.GetName(best.id_A),
        distance_m=float(best.distance),
        normal_W=-np.asarray(best.nhat_BA_W),
        robot_radius_m=robot_radius,
        robot_on_cap=robot_cap,
        robot_axis_W=robot_axis,
        obstacle_radius_m=obstacle_radius,
        obstacle_on_cap=obstacle_cap,
        obstacle_axis_W=obstacle_axis,
        obstacle_modulus_Pa=modulus,
        relative_velocity_W=relative,
    )


def robot_contact_surfaces(built: ArmDiagram, plant_states, obstacle_index: int) -> list:
    """The robot-obstacle hydroelastic contact surfaces at logged plant states.

    Re-poses the scene at each state (the contact surface is geometry: the
    one the plant's step at that state used) and keeps the surfaces between
    a robot geometry and the obstacle's; the pressure is the surface's
    hydroelastic pressure field e_MN.

    Args:
        built: the diagram the states were logged from.
        plant_states: columns of ``ArmRunLog.plant_state`` (iterable).
        obstacle_index: the obstacle.

    Returns:
        Per state (area m^2, peak pressure Pa) summed / maximised over the
        robot's surfaces with the obstacle, or None where there is none (no
        contact, or point contact: the area is unknown).
    """
    from pydrake.geometry import HydroelasticContactRepresentation

    arm = built.scene.arm
    plant = arm.plant
    context = built.diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    graph_context = arm.scene_graph.GetMyContextFromRoot(context)
    robot_ids = set(arm.robot_geometry_ids)
    obstacle_ids = set(arm.obstacles[obstacle_index].geometry_ids)
    representation = HydroelasticContactRepresentation.kPolygon
    result = []
    for state in plant_states:
        plant.SetPositionsAndVelocities(plant_context, state)
        query = arm.scene_graph.get_query_output_port().Eval(graph_context)
        surfaces, _ = query.ComputeContactSurfacesWithFallback(representation)
        area_m2, peak_Pa = 0.0, None
        for surface in surfaces:
            pair = {surface.id_M(), surface.id_N()}
            if not (pair & robot_ids and pair & obstacle_ids):
                continue
            field = surface.poly_e_MN() if not surface.is_triangle() else surface.tri_e_MN()
            pressures = [field.EvaluateAtVertex(v) for v in range(surface.num_vertices())]
            area_m2 += surface.total_area()
            peak_Pa = max(max(pressures), peak_Pa or 0.0)
        result.append(None if peak_Pa is None else (area_m2, peak_Pa))
    return result


def contact_force_on_body_N(arm: ArmScene, results, body_index) -> np.ndarray:
    """The sum of the ContactResults forces on one body (N, world).

    Point pairs report the force on body B, hydroelastic contacts the force
    on the body of geometry M (``F_Ac_W``); the opposite body gets the
    negative.

    Args:
        arm: the scene.
        results: the plant's ContactResults.
        body_index: the body.
    """
    inspector = arm.scene_graph.model_inspector()
    plant = arm.plant

    def body_of(geometry_id):
        return plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id)).index()

    total = np.zeros(3)
    for index in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(index)
        if info.bodyB_index() == body_index:
            total += info.contact_force()
        elif info.bodyA_index() == body_index:
            total -= info.contact_force()
    for index in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(index)
        surface = info.contact_surface()
        force = info.F_Ac_W().translational()
        if body_of(surface.id_M()) == body_index:
            total += force
        elif body_of(surface.id_N()) == body_index:
            total -= force
    return total


def joint_reference_trajectory(scenario: ArmScenario, duration_s: float, rate_hz: float = 200.0):
    """The TCP reference as a joint trajectory (IK along it), for joint-space baselines.

    Args:
        scenario: the arm scenario (reference and orientation).
        duration_s: how long (s).
        rate_hz: IK samples per second.

    Returns:
        A cubic Hermite PiecewisePolynomial of q(t) (its derivative is v(t)).
    """
    from pydrake.trajectories import PiecewisePolynomial

    control = make_arm_control_plant(scenario.robot.model_config())
    plant = control.plant
    context = plant.CreateDefaultContext()
    reference = scenario.reference
    count = max(2, int(np.ceil(duration_s * rate_hz)) + 1)
    times = np.linspace(0.0, duration_s, count)
    joints = control.info.num_joints
    positions = np.empty((joints, count))
    velocities = np.empty((joints, count))
    seed = control.info.home_position_rad
    for index, time_s in enumerate(times):
        q = tcp_inverse_kinematics(
            control, reference.position_m(time_s), reference.orientation_rpy_rad, seed
        )
        plant.SetPositions(context, q)
        jacobian = plant.CalcJacobianSpatialVelocity(
            context,
            JacobianWrtVariable.kV,
            control.tcp_frame,
            np.zeros(3),
            plant.world_frame(),
            plant.world_frame(),
        )
        twist = np.concatenate((np.zeros(3), reference.velocity_m_per_s(time_s)))
        positions[:, index] = q
        velocities[:, index] = np.linalg.lstsq(jacobian, twist, rcond=None)[0]
        seed = q
    return PiecewisePolynomial.CubicHermite(times, positions, velocities)


def build_arm_cpp_reference_diagram(scenario: ArmScenario, *, contact_model: str | None = None):
    """The arm diagram with the MSEA systems replaced by C++ (speed baseline).

    The same scene (plant, human paths, table), the same range sensor with
    its random sources, the TCP reference source and the same loggers at the
    same rates; the ArmTaskController, PerceptionEstimator, StageFsm and
    TankImpedanceController are replaced by Drake's C++
    ``InverseDynamicsController`` (kp = 100 /s^2, kd = 20 /s) tracking the
    TCP reference as a joint trajectory (:func:`joint_reference_trajectory`),
    and constant sources stand in for their logged outputs. The baseline of
    ``benchmarks/arm_speed.py``.

    Returns:
        (diagram, arm scene).
    """
    from pydrake.systems.controllers import InverseDynamicsController
    from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource

    period_s = scenario.robot.control_period_s
    builder = DiagramBuilder()
    arm = add_arm_scene(builder, scene_config(scenario, contact_model))
    count = len(arm.obstacles)
    sensor = add_scenario_range_sensor(builder, arm, scenario.stack_config())
    add_cartesian_reference(builder, scenario.reference)
    control = make_arm_control_plant(scenario.robot.model_config())
    joints = control.info.num_joints
    controller = builder.AddNamedSystem(
        "cpp_inverse_dynamics",
        InverseDynamicsController(
            control.plant,
            kp=np.full(joints, 100.0),
            ki=np.zeros(joints),
            kd=np.full(joints, 20.0),
            has_reference_acceleration=False,
        ),
    )
    trajectory = joint_reference_trajectory(scenario, scenario.duration_s + 1.0)
    desired = builder.AddNamedSystem(
        "joint_reference", TrajectorySource(trajectory, output_derivative_order=1)
    )
    builder.Connect(arm.robot_state_output_port, controller.get_input_port_estimated_state())
    builder.Connect(desired.get_output_port(), controller.get_input_port_desired_state())
    builder.Connect(
        add_joint_damping_compensation(
            builder, control, arm.robot_state_output_port, controller.get_output_port_control()
        ),
        arm.robot_actuation_input_port,
    )
    force_hold = builder.AddNamedSystem(
        "human_contact_force_hold", ZeroOrderHold(period_s, 3 * count)
    )
    builder.Connect(add_human_contact_forces(builder, arm), force_hold.get_input_port())

    def constant(name, size):
        return builder.AddNamedSystem(name, ConstantVectorSource(np.zeros(size))).get_output_port()

    ports = {
        "robot_state": arm.robot_state_output_port,
        "task": constant("task_stand_in", len(TASK_TELEMETRY_FIELDS)),
        "telemetry": constant("telemetry_stand_in", len(TELEMETRY_FIELDS)),
        "decision": constant("decision_stand_in", 2 + len(METRIC_FIELDS)),
        "human_forces": force_hold.get_output_port(),
        "contact_axes": sensor.GetOutputPort("contact_normal_W"),
        "axis_state": sensor.GetOutputPort("robot_witness_W"),
        "plant_state": arm.plant.get_state_output_port(),
    }
    for port in ports.values():
        LogVectorOutput(port, builder, period_s)
    for obstacle in arm.obstacles:
        LogVectorOutput(obstacle.state_output_port, builder, period_s)
    diagram = builder.Build()
    return diagram, arm
