"""The arm scene's configuration from a scenario, with q(0) from inverse kinematics.

``scene_config(scenario)`` is the ``ArmSceneConfig`` that
``msea_drake.scenes.arm.world.add_arm_scene`` builds the plant, table and
person from: the scenario's ``scene`` section (embedded, not copied), the
robot's model keys and period, and the joint angles q(0) that put the TCP on
its reference at t = 0 (:func:`tcp_inverse_kinematics` on the robot-only
control plant).

It sits below both the diagram builder (``msea_drake.scenes.arm.diagram``,
which re-exports both names) and the Meshcat framing
(``msea_drake.scenes.arm.visualization``'s ``scenario_framing``), which both need it.
"""

import dataclasses

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.multibody.tree import JacobianWrtVariable

from msea_drake.scenes.arm.control_plant import make_arm_control_plant
from msea_drake.scenes.arm.scenario import ArmScenario
from msea_drake.scenes.arm.world_config import ArmSceneConfig, plant_config


def tcp_inverse_kinematics(
    control_plant,
    position_m,
    orientation_rpy_rad,
    seed_rad=None,
    *,
    iterations: int = 200,
    tolerance_m: float = 1e-9,
) -> np.ndarray:
    """Joint angles that put the TCP at a pose (damped least squares).

    Args:
        control_plant: an ``ArmControlPlant``.
        position_m: the TCP position (m), world.
        orientation_rpy_rad: the TCP orientation (roll, pitch, yaw).
        seed_rad: the start (and the redundancy's preferred posture);
            None: the robot's home posture.
        iterations: at most this many Newton steps.
        tolerance_m: stop once the pose error norm is below it.

    Returns:
        q (n,) (rad) within the joint limits.

    Raises:
        ValueError: if the pose is not reached to 1e-6 (out of reach).
    """
    plant = control_plant.plant
    context = plant.CreateDefaultContext()
    target_rotation = RollPitchYaw(orientation_rpy_rad).ToRotationMatrix().matrix()
    target_position = np.asarray(position_m, dtype=float)
    info = control_plant.info
    if seed_rad is None:
        seed_rad = info.home_position_rad
    q = np.array(seed_rad, dtype=float)
    low = info.position_limits_rad[:, 0] + 1e-3
    high = info.position_limits_rad[:, 1] - 1e-3
    error_norm = np.inf
    for _ in range(iterations):
        plant.SetPositions(context, q)
        pose = control_plant.tcp_frame.CalcPoseInWorld(context)
        rotation = pose.rotation().matrix()
        error = np.concatenate(
            (
                0.5 * np.cross(rotation.T, target_rotation.T).sum(axis=0),
                target_position - pose.translation(),
            )
        )
        error_norm = float(np.linalg.norm(error))
        if error_norm < tolerance_m:
            break
        jacobian = plant.CalcJacobianSpatialVelocity(
            context,
            JacobianWrtVariable.kV,
            control_plant.tcp_frame,
            np.zeros(3),
            plant.world_frame(),
            plant.world_frame(),
        )
        damping = 1e-4
        step = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + damping * np.eye(6), error)
        # Pull the redundant direction toward the seed posture.
        null = np.eye(q.size) - np.linalg.pinv(jacobian) @ jacobian
        q = np.clip(q + step + 0.1 * null @ (np.asarray(seed_rad) - q), low, high)
    if error_norm > 1e-6:
        raise ValueError(
            f"position_m = {tuple(target_position)!r} is out of range: the TCP cannot reach it "
            f"with orientation {tuple(orientation_rpy_rad)!r} (pose error {error_norm:.3g})"
        )
    return q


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
    robot = scenario.robot.model_config()
    control = make_arm_control_plant(robot)
    q0 = tcp_inverse_kinematics(control, reference.position_m(0.0), reference.orientation_rpy_rad)
    return ArmSceneConfig(
        plant=plant_config(section, scenario.robot.control_period_s),
        robot=robot,
        robot_initial_position_rad=tuple(q0),
        scene=section,
    )
