"""The arm scene's configuration from a scenario, with q(0) from inverse kinematics.

``scene_config(scenario)`` is the ``ArmSceneConfig`` that
``msea_drake.scenes.arm.world.add_arm_scene`` builds the plant, table and
person from: the scenario's ``scene`` section (embedded, not copied), the
robot's model keys and period, and the joint angles q(0) that put the TCP on
its reference at t = 0 (:func:`msea_drake.scenes.arm.inverse_kinematics.tcp_inverse_kinematics`
on the robot-only control plant, re-exported here).

It sits below both the diagram builder (``msea_drake.scenes.arm.diagram``,
which re-exports both names) and the Meshcat framing
(``msea_drake.scenes.arm.visualization``'s ``scenario_framing``), which both need it.
"""

import dataclasses

from msea_drake.scenes.arm.control_plant import make_arm_control_plant
from msea_drake.scenes.arm.inverse_kinematics import tcp_inverse_kinematics
from msea_drake.scenes.arm.scenario import ArmScenario
from msea_drake.scenes.arm.world_config import ArmSceneConfig, plant_config

__all__ = ["scene_config", "tcp_inverse_kinematics"]


def scene_config(scenario: ArmScenario, contact_model: str | None = None) -> ArmSceneConfig:
    """The ArmSceneConfig of a scenario; q(0) puts the TCP on its reference.

    Args:
        scenario: the arm scenario; its ``scene`` section is embedded as is
            (``ArmSceneConfig.scene``), its robot's model keys and period
            make the robot and the plant's step.
        contact_model: overrides ``scenario.scene.contact_model`` (in the
            plant and the embedded section).
    """
    section = scenario.scene
    if contact_model:
        section = dataclasses.replace(section, contact_model=contact_model)
    reference = scenario.reference
    robot = scenario.robot
    control = make_arm_control_plant(robot)
    q0 = tcp_inverse_kinematics(control, reference.position_m(0.0), reference.orientation_rpy_rad)
    return ArmSceneConfig(
        plant=plant_config(section, scenario.robot.control_period_s),
        robot=robot,
        robot_initial_position_rad=tuple(q0),
        scene=section,
    )
