"""The arm's controller side as one Diagram on the station's ports.

:func:`build_arm_controller_diagram` builds, for any controller of the table
(``msea_drake.controllers.registry``), the TCP reference, the
``ArmTaskController`` and the MSEA stack (perception estimator, stage FSM,
tank-based impedance controller) as a Diagram whose ports are exactly the
arm station's contract (``msea_drake.scenes.arm.station``): its inputs are
what the station outputs, its output is the joint torque the station takes.
It builds no plant of the world, no person and no sensor, so it cannot tell
whether the station runs in this process, in another one
(``msea_drake.hardware``) or is a real robot with a perception process.

Input ports (the station's outputs): ``robot_state`` (2 n), ``range_m`` (N),
``range_valid`` (N), ``closest_pairs`` (N rows of ``CLOSEST_PAIR_FIELDS``),
``interaction_force_N`` (3) and, with ``bubble_shape=True``,
``bubble_shape`` (2 N). Output ports: ``joint_torque`` (n, N m, within the
model's effort limits), and for a loop's bookkeeping ``fault`` (the task
controller's latched flag) and ``stage`` (the FSM's).

It is a ``Diagram`` of discrete systems at T_R only (no continuous state):
a loop that fixes the inputs with the newest messages at t, reads
``joint_torque`` and advances the Context to t + T_R computes what the
in-process arm diagram computes at that tick.
"""

import dataclasses

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import PassThrough

from msea_drake.controllers.registry import (
    controller_spec,
    kinetic_guard_limit_J,
    press_limits_N,
)
from msea_drake.diagrams.msea_stack import MseaStack, add_msea_stack
from msea_drake.scenes.arm.control_plant import make_arm_control_plant
from msea_drake.scenes.arm.msea_scene import ArmMseaScene
from msea_drake.scenes.arm.scenario import ArmScenario
from msea_drake.scenes.arm.station_ports import StationPorts
from msea_drake.systems.range_sensor import CLOSEST_PAIR_SIZE


class _RemoteSensor:
    """The sensor ports a stack reads, from pass-throughs of the Diagram's inputs."""

    def __init__(self, ports: dict):
        self._ports = ports

    def GetOutputPort(self, name: str):
        return self._ports[name]

    def HasOutputPort(self, name: str) -> bool:
        return name in self._ports


@dataclasses.dataclass
class ArmControllerDiagram:
    """A built controller Diagram and its handles.

    Attributes:
        diagram: the Diagram (ports in the module doc).
        scenario: the ArmScenario it was built from.
        controller_name: the controller's row of the table.
        scene: the ArmMseaScene (the task controller) on the remote ports.
        stack: the MSEA stack's handles.
        num_joints: n.
        num_obstacles: N.
    """

    diagram: Diagram
    scenario: ArmScenario
    controller_name: str
    scene: ArmMseaScene
    stack: MseaStack
    num_joints: int
    num_obstacles: int


def build_arm_controller_diagram(
    scenario: ArmScenario,
    controller_name: str,
    *,
    robot_geometries: tuple,
    body_regions: tuple,
    bubble_shape: bool = False,
    wrap_system=None,
) -> ArmControllerDiagram:
    """Builds the controller side of the arm on the station's port contract.

    Args:
        scenario: the arm experiment (reference, task gains, stack).
        controller_name: a row of the controller table (IC, SEA, SSM, PFL,
            MSEA).
        robot_geometries: per robot geometry of the station's sensor, in its
            index order: (robot body name, X_BG) (``StationPorts``).
        body_regions: per obstacle its body region (N of them).
        bubble_shape: whether the station sends a perceived bubble shape
            (a depth camera with ``bubble_shape: perceived``).
        wrap_system: None, or ``wrap_system(system) -> system`` applied to
            the ArmTaskController and the stack's systems (the Python floor
            of ``benchmarks/lcm_loop.py``, ``msea_drake.diagrams.floor``).

    Returns:
        The Diagram and its handles.
    """
    spec = controller_spec(controller_name)
    count = len(body_regions)
    if count < 1:
        raise ValueError(f"body_regions = {body_regions!r} is not allowed: at least 1 obstacle")
    # The robot's size comes from the controller's own model.
    joints = make_arm_control_plant(scenario.robot).info.num_joints
    builder = DiagramBuilder()

    def pass_through(name: str, size: int):
        system = builder.AddNamedSystem(f"{name}_in", PassThrough(size))
        builder.ExportInput(system.get_input_port(), name)
        return system.get_output_port()

    state = pass_through("robot_state", 2 * joints)
    sensor_ports = {
        "range_m": pass_through("range_m", count),
        "valid": pass_through("range_valid", count),
        "closest_pairs": pass_through("closest_pairs", CLOSEST_PAIR_SIZE * count),
    }
    if bubble_shape:
        sensor_ports["bubble_shape"] = pass_through("bubble_shape", 2 * count)
    force = pass_through("interaction_force_N", 3)
    torque = builder.AddNamedSystem("joint_torque_out", PassThrough(joints))
    builder.ExportOutput(torque.get_output_port(), "joint_torque")
    ports = StationPorts(
        joint_torque=torque.get_input_port(),
        robot_state=state,
        range_m=sensor_ports["range_m"],
        range_valid=sensor_ports["valid"],
        closest_pairs=sensor_ports["closest_pairs"],
        bubble_shape=sensor_ports.get("bubble_shape"),
        interaction_force_N=force,
        robot_geometries=tuple(robot_geometries),
        body_regions=tuple(body_regions),
    )
    stack_config = scenario.stack_config(body_regions=ports.body_regions)
    scene = ArmMseaScene(
        builder,
        ports,
        scenario.controller_config(),
        sea="orthogonal_damping" in spec.uses,
        wrap_system=wrap_system,
        time_scaled="path_time_scaling" in spec.uses,
        neighbour_guard="neighbour_guard" in spec.uses,
        press_limits_N=press_limits_N(stack_config),
        kinetic_energy_limit_J=kinetic_guard_limit_J(spec, stack_config),
    )
    stack = add_msea_stack(
        builder,
        scene,
        stack_config,
        controller_name,
        wrap_system=wrap_system,
        sensor=_RemoteSensor(sensor_ports),
    )
    scene.connect_time_scaling(builder, stack)
    builder.ExportOutput(scene.task.GetOutputPort("fault"), "fault")
    builder.ExportOutput(stack.fsm.GetOutputPort("stage"), "stage")
    diagram = builder.Build()
    diagram.set_name(f"arm_controller_{controller_name.lower()}")
    return ArmControllerDiagram(diagram, scenario, controller_name, scene, stack, joints, count)
