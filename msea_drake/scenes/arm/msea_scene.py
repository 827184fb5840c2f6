"""The arm's side of the ``Scene`` protocol of the MSEA stack: :class:`ArmMseaScene`.

It adds the TCP reference, the robot-only control plant's
``ArmTaskController`` and its ZeroOrderHold and wires the plant to them; its
hooks wire them to the stack (``msea_drake.diagrams.msea_stack``). Moved
from ``msea_drake.scenes.arm.diagram``, which re-exports it.
"""

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ZeroOrderHold

from msea_drake.core.ssm import PathTimeScaling
from msea_drake.diagrams.msea_stack import MseaStack
from msea_drake.scenes.arm.blocks import add_cartesian_reference, add_joint_damping_compensation
from msea_drake.scenes.arm.control_plant import make_arm_control_plant
from msea_drake.scenes.arm.scenario import ArmControllerConfig
from msea_drake.scenes.arm.scene_config import tcp_inverse_kinematics
from msea_drake.scenes.arm.station_ports import StationPorts
from msea_drake.systems.arm_task_controller import ArmTaskController
from msea_drake.systems.time_scaled_reference import TimeScaledReference


class ArmMseaScene:
    """The arm scene as a scene of the MSEA stack (``msea_drake.diagrams.msea_stack``).

    Construction adds the TCP reference, the robot-only control plant's
    :class:`ArmTaskController` and its ZeroOrderHold (the axis positions s_i)
    and wires the plant to it; the hooks then wire it to the stack.

    Args (besides the builder):
        config: what the controller side reads
            (:meth:`~msea_drake.scenes.arm.scenario.ArmScenario.controller_config`).
        sea: the orthogonal impedance obeys the SEA limits (the SEA
            baseline, ``task.orthogonal_law: sea``).
        time_scaled: SSM's time-scaled reference.
        neighbour_guard: the task controller's neighbour guard
            (``task.neighbour_guard``; MSEA).
        kinetic_energy_limit_J: E_SAFE for the task controller's Stage III
            kinetic guard (``task.kinetic_guard``; MSEA); None: no guard.
        station: the in-process :class:`~msea_drake.scenes.arm.station.ArmStation`,
            or only its port contract (a
            :class:`~msea_drake.scenes.arm.station.StationPorts`) when the
            world runs elsewhere; the controller reads and writes nothing
            else.

    Attributes:
        arm: the ArmScene (plant, obstacles, ...), or None for a remote
            station.
        ports: the station's port contract.
        task: the ArmTaskController.
        reference_output_port: [p_ref, dp_ref/dt] (6).
        human_contact_forces_output_port: the contact force on each obstacle
            (3 N), unsampled (it depends on the actuation: log it through a
            ZeroOrderHold); None for a remote station.
        plus the ``Scene`` attributes.
    """

    def __init__(
        self,
        builder: DiagramBuilder,
        station,
        config: ArmControllerConfig,
        sea: bool,
        wrap_system=None,
        time_scaled: bool = False,
        neighbour_guard: bool = False,
        press_limits_N: tuple | None = None,
        kinetic_energy_limit_J: float | None = None,
    ):
        # In process the station's handles come along (logging, replays,
        # contact analysis); a remote station is its port contract only
        # (msea_drake.scenes.arm.controller_diagram).
        in_process = not isinstance(station, StationPorts)
        ports = station.ports if in_process else station
        arm = station.arm if in_process else None
        self.station = station
        self.ports = ports
        self.arm = arm
        self.robot_actuation_input_port = ports.joint_torque
        self.robot_state_output_port = ports.robot_state
        if arm is not None:
            self.plant = arm.plant
            self.scene_graph = arm.scene_graph
            self.robot_model = arm.robot_model
            self.contact_results_output_port = arm.contact_results_output_port
            self.robot_geometry_ids = arm.robot_geometry_ids
            self.obstacles = arm.obstacles
            # Read by add_range_sensor (None: every pair queried one by one).
            self.sensor_broadphase_distance_m = arm.sensor_broadphase_distance_m
        else:
            # Only their count is read (add_msea_stack) when the sensor is given.
            self.obstacles = ports.body_regions
        period_s = config.control_period_s
        count = ports.num_obstacles
        self.control = make_arm_control_plant(config.robot)
        if arm is not None:
            home_rad = arm.plant.GetDefaultPositions(arm.robot_model)
        else:
            # The station's q(0): the same inverse kinematics on the same model.
            reference = config.reference
            home_rad = tcp_inverse_kinematics(
                self.control, reference.position_m(0.0), reference.orientation_rpy_rad
            )
        task = config.task
        # SSM replays the reference at the S_p-allowed path rate (its inputs
        # are wired to the stack by ``connect_time_scaling``); the other
        # controllers track the C++ sinusoid.
        self.time_scaled_reference = None
        if time_scaled:
            self.time_scaled_reference = builder.AddNamedSystem(
                "time_scaled_reference",
                TimeScaledReference(
                    config.reference,
                    PathTimeScaling(config.ssm, config.ssm_path),
                    config.estimator,
                    count,
                ),
            )
            self.reference_output_port = self.time_scaled_reference.GetOutputPort("reference")
        else:
            self.reference_output_port = add_cartesian_reference(builder, config.reference)
        #: q(0), the posture the null-space term holds (rad).
        self.task_home_rad = home_rad
        task_controller = ArmTaskController(
            self.control,
            # In the order the range sensor counts them (add_contact_axes
            # checks it).
            ports.robot_geometries,
            count,
            control_period_s=period_s,
            stiffness_N_per_m=task.stiffness_N_per_m,
            damping_N_s_per_m=task.damping_N_s_per_m,
            rotational_stiffness_N_m_per_rad=task.rotational_stiffness_N_m_per_rad,
            rotational_damping_N_m_s_per_rad=task.rotational_damping_N_m_s_per_rad,
            posture_position_rad=home_rad,
            posture_stiffness_N_m_per_rad=task.posture_stiffness_N_m_per_rad,
            posture_damping_N_m_s_per_rad=task.posture_damping_N_m_s_per_rad,
            reference_orientation_rpy_rad=config.reference.orientation_rpy_rad,
            sea_limits=config.sea if sea and task.orthogonal_law == "sea" else None,
            # MSEA's speed limit towards the other obstacles in reach
            # (msea_drake.core.neighbour_guard).
            neighbour_guard=task.neighbour_guard if neighbour_guard else None,
            # ... and its press limit on the touching ones: eq. (20)'s bound.
            press_limits_N=press_limits_N if neighbour_guard else None,
            # ... and its Stage III kinetic guard (msea_drake.core.kinetic_guard).
            kinetic_guard=task.kinetic_guard if kinetic_energy_limit_J is not None else None,
            kinetic_energy_limit_J=kinetic_energy_limit_J,
        )
        wrap = wrap_system or (lambda system: system)
        self.task = builder.AddNamedSystem("arm_task_controller", wrap(task_controller))
        builder.Connect(ports.robot_state, self.task.GetInputPort("robot_state"))
        builder.Connect(self.reference_output_port, self.task.GetInputPort("reference"))
        self.human_contact_forces_output_port = (
            station.human_contact_forces_output_port if arm is not None else None
        )
        self.interaction_force_output_port = ports.interaction_force_N
        hold = builder.AddNamedSystem("axis_state_hold", ZeroOrderHold(period_s, 4 * count))
        builder.Connect(self.task.GetOutputPort("next_axis_state"), hold.get_input_port())
        builder.Connect(hold.get_output_port(), self.task.GetInputPort("axis_state"))
        self._axis_state_hold = hold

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
        """The arm scene's initial state (robot at rest on its reference).

        Nothing to set for a remote station: its own process sets it.
        """
        if self.arm is not None:
            self.station.set_initial_state(root_context)

    def add_contact_axes(self, builder: DiagramBuilder, range_sensor):
        """The sensor's closest pairs (normals, witness points) into the projection."""
        if self.arm is not None and tuple(range_sensor.robot_geometry_ids) != tuple(
            self.robot_geometry_ids
        ):
            raise ValueError(
                "range_sensor.robot_geometry_ids is not allowed: it must be the scene's "
                "robot_geometry_ids in the same order (the projection maps the sensor's "
                "geometry index to a body)"
            )
        builder.Connect(self.ports.closest_pairs, self.task.GetInputPort("closest_pairs"))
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
