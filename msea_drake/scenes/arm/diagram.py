"""Builds the arm diagram: the arm (default: the Panda), the person, MSEA along u.

``build_arm_diagram(scenario, MSEA)`` adds the arm station
(``msea_drake.scenes.arm.station``: the plant with the arm, table and
person, the range sensor and the contact force on the person), then the
controller side, which reads only the station's ports and writes only its
joint torque: the TCP's Cartesian reference (C++ ``Sine``), the arm's side
of the ``Scene`` protocol (:class:`ArmMseaScene`, around one
:class:`~msea_drake.systems.arm_task_controller.ArmTaskController`) and the
unchanged MSEA stack (``add_msea_stack``)::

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

This module holds the builder, :func:`build_arm_diagram`; its parts are
modules of their own, whose names it re-exports: the shared blocks
(``msea_drake.scenes.arm.blocks``), the arm's side of the ``Scene`` protocol
(``msea_scene``), the built diagram's handles (``handles``), the run log and
:func:`simulate_arm` (``run_log``), the contact-pair queries
(``contact_pairs``) and the C++ reference diagram (``cpp_reference``).
"""

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, ZeroOrderHold

from msea_drake.controllers.registry import (
    controller_spec,
    kinetic_guard_limit_J,
    press_limits_N,
)
from msea_drake.diagrams.msea_stack import add_msea_stack
from msea_drake.scenes.arm.blocks import (
    HELD_REFERENCE_KNOT_S,
    add_cartesian_reference,
    add_joint_damping_compensation,
)
from msea_drake.scenes.arm.contact_pairs import (
    AnalyticPair,
    ContactPair,
    analytic_capsule_pair,
    closest_contact_pair,
    closest_geometry_pair,
    contact_force_on_body_N,
    robot_contact_surfaces,
)
from msea_drake.scenes.arm.cpp_reference import (
    build_arm_cpp_reference_diagram,
    joint_reference_trajectory,
)
from msea_drake.scenes.arm.handles import ArmDiagram
from msea_drake.scenes.arm.msea_scene import ArmMseaScene
from msea_drake.scenes.arm.run_log import ArmRunLog, read_arm_logs, simulate_arm
from msea_drake.scenes.arm.scenario import ArmScenario
from msea_drake.scenes.arm.scene_config import scene_config, tcp_inverse_kinematics
from msea_drake.scenes.arm.station import add_arm_station, add_human_contact_forces

__all__ = [
    "HELD_REFERENCE_KNOT_S",
    "AnalyticPair",
    "ArmDiagram",
    "ArmMseaScene",
    "ArmRunLog",
    "ContactPair",
    "add_cartesian_reference",
    "add_human_contact_forces",
    "add_joint_damping_compensation",
    "analytic_capsule_pair",
    "build_arm_cpp_reference_diagram",
    "build_arm_diagram",
    "closest_contact_pair",
    "closest_geometry_pair",
    "contact_force_on_body_N",
    "joint_reference_trajectory",
    "read_arm_logs",
    "robot_contact_surfaces",
    "scene_config",
    "simulate_arm",
    "tcp_inverse_kinematics",
]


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
    # What the controller side reads, derived once (ArmScenario.controller_config).
    controller_config = scenario.controller_config()
    period_s = controller_config.control_period_s
    builder = DiagramBuilder()
    # The world (plant, person, sensing) and the controller side meet at the
    # station's ports (msea_drake.scenes.arm.station).
    station = add_arm_station(builder, scenario, contact_model=contact_model)
    arm = station.arm
    # PFL's cap and MSEA's press limits read the body region of each
    # obstacle: the built scene's regions, in its obstacle order (the stack's).
    stack_config = scenario.stack_config(body_regions=station.ports.body_regions)
    scene = ArmMseaScene(
        builder,
        station,
        controller_config,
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
        sensor=station.sensor,
    )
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
            controller_config.reference,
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
