"""The arm diagram's C++ reference: the MSEA systems replaced by Drake's C++ (a speed baseline).

:func:`build_arm_cpp_reference_diagram` (the baseline of
``benchmarks/arm_speed.py``) and :func:`joint_reference_trajectory`, the TCP
reference as a joint trajectory. Moved from ``msea_drake.scenes.arm.diagram``,
which re-exports them.
"""

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, ZeroOrderHold

from msea_drake.scenes.arm.blocks import add_cartesian_reference, add_joint_damping_compensation
from msea_drake.scenes.arm.control_plant import make_arm_control_plant
from msea_drake.scenes.arm.scenario import ArmScenario
from msea_drake.scenes.arm.scene_config import tcp_inverse_kinematics
from msea_drake.scenes.arm.station import add_arm_station
from msea_drake.systems.arm_task_controller import TASK_TELEMETRY_FIELDS
from msea_drake.systems.controller import TELEMETRY_FIELDS
from msea_drake.systems.stage_fsm import METRIC_FIELDS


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

    control = make_arm_control_plant(scenario.robot)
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
    # The same station as the MSEA diagrams (msea_drake.scenes.arm.station):
    # the baseline differs in the controller side only.
    station = add_arm_station(builder, scenario, contact_model=contact_model)
    arm = station.arm
    sensor = station.sensor
    count = len(arm.obstacles)
    add_cartesian_reference(builder, scenario.reference)
    control = make_arm_control_plant(scenario.robot)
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
    builder.Connect(station.human_contact_forces_output_port, force_hold.get_input_port())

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
