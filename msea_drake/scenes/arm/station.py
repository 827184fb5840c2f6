"""The arm's world as a station with ports: :class:`ArmStation`.

Everything on the robot's side of the control boundary, as a real cell has
it: the MultibodyPlant (the arm, the table, the person on its paths,
compliant contact), its SceneGraph, the exteroceptive sensor (the range
sensor, or the rendered depth camera of ``sensor.kind: depth_camera``) and
the force sensing of the contact with the person. The controller side
(``msea_drake.scenes.arm.msea_scene``: the TCP reference, the
``ArmTaskController`` and the MSEA stack) reads only the station's outputs
and writes only its input, so the same controller can drive the station in
this process, in another one, or a real robot that offers the same ports.

The port contract (:class:`StationPorts`):

=======================  ==========  =============================================
port                     size        what
=======================  ==========  =============================================
``joint_torque`` (in)    n           commanded joint torques (N m); the plant
                                     clamps them to the model's effort limits
``robot_state``          2 n         [q (rad), v (rad/s)] of the robot
``range_m``              N           the sensor's range readings (m), sampled
                                     and held every T_s (noise, dropout)
``range_valid``          N           1 where a reading arrived, 0 on a dropout
``closest_pairs``        N rows      per obstacle: gap, unit normal u, the
                                     witness points in world and in the robot
                                     geometry's frame, that geometry's index
                                     (``CLOSEST_PAIR_FIELDS``)
``bubble_shape``         2 N         depth camera only: perceived curvature
                                     and meeting angle per obstacle (eq. 10)
``interaction_force_N``  3           the force between robot and person, world
                                     (the sum over the person's parts): F_I
=======================  ==========  =============================================

with n the robot's joints and N the person's parts (obstacles). What the
controller side must also know to read ``closest_pairs`` is data, not a port:
``robot_geometries``, per robot geometry of the sensor in its index order,
the name of the robot body it is attached to and its pose in that body's
frame; and the obstacles' count and body regions.

Logging and analysis read more than the contract: the contact force on each
part (``human_contact_forces_output_port``), each part's state and the
plant's full state. They are the simulator's, not the controller's.

The station adds its systems in the order the arm diagram always had for
them (plant, sensor with its random sources, contact forces), so a seeded
run draws the same noise as before the split.
"""

import dataclasses

import numpy as np
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import MatrixGain, Multiplexer

from msea_drake.diagrams.msea_stack import add_scenario_range_sensor
from msea_drake.scenes.arm.scenario import ArmScenario
from msea_drake.scenes.arm.scene_config import scene_config
from msea_drake.scenes.arm.station_ports import StationPorts
from msea_drake.scenes.arm.world import ArmScene, add_arm_scene


@dataclasses.dataclass(frozen=True)
class ArmStation:
    """The simulated arm station (module doc) and its handles.

    Attributes:
        arm: the ArmScene (plant, SceneGraph, robot, table, person).
        sensor: the range sensor or depth camera system (its ports are
            those of ``ports``; visualisation reads its witness points).
        ports: the port contract.
        human_contact_forces_output_port: the contact force on each part
            (3 N), world, unsampled (it depends on the joint torque: log it
            through a ZeroOrderHold).
    """

    arm: ArmScene
    sensor: object
    ports: StationPorts
    human_contact_forces_output_port: OutputPort

    def set_initial_state(self, root_context) -> None:
        """The station's initial state: the robot at rest, the person on its path.

        Args:
            root_context: a Context of the diagram that contains the station.
        """
        self.arm.set_initial_state(root_context)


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


def robot_geometries(arm: ArmScene) -> tuple:
    """Per robot geometry of the sensor: (body name, X_BG), in the sensor's order.

    Args:
        arm: the ArmScene.
    """
    inspector = arm.scene_graph.model_inspector()
    return tuple(
        (
            arm.plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id)).name(),
            inspector.GetPoseInFrame(geometry_id),
        )
        for geometry_id in arm.robot_geometry_ids
    )


def add_arm_station(
    builder: DiagramBuilder, scenario: ArmScenario, *, contact_model: str | None = None
) -> ArmStation:
    """Adds the arm station of a scenario to a builder.

    Args:
        builder: the builder.
        scenario: the arm experiment (its scene, robot and sensor sections).
        contact_model: overrides ``scenario.scene.contact_model``.

    Returns:
        The station; its ``joint_torque`` input is left for the controller.
    """
    arm = add_arm_scene(builder, scene_config(scenario, contact_model))
    sensor = add_scenario_range_sensor(builder, arm, scenario.stack_config())
    contact_forces = add_human_contact_forces(builder, arm)
    count = len(arm.obstacles)
    # The force on the robot from all parts, in world (C++: no Python call
    # per tick; the FSM takes its norm). The sign flip of the reaction does
    # not change the norm.
    total = builder.AddNamedSystem(
        "human_contact_force_sum", MatrixGain(np.hstack([np.eye(3)] * count))
    )
    builder.Connect(contact_forces, total.get_input_port())
    ports = StationPorts(
        joint_torque=arm.robot_actuation_input_port,
        robot_state=arm.robot_state_output_port,
        range_m=sensor.GetOutputPort("range_m"),
        range_valid=sensor.GetOutputPort("valid"),
        closest_pairs=sensor.GetOutputPort("closest_pairs"),
        bubble_shape=sensor.GetOutputPort("bubble_shape")
        if sensor.HasOutputPort("bubble_shape")
        else None,
        interaction_force_N=total.get_output_port(),
        robot_geometries=robot_geometries(arm),
        body_regions=tuple(obstacle.body_region for obstacle in arm.obstacles),
    )
    return ArmStation(arm, sensor, ports, contact_forces)
