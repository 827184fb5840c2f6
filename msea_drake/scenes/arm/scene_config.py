"""The arm scene's configuration from a scenario, with q(0) from inverse kinematics.

``scene_config(scenario)`` is the ``ArmSceneConfig`` that
``msea_drake.scenes.arm.world.add_arm_scene`` builds the plant, table and
person from: the scenario's robot, plant and person sections, and the joint
angles q(0) that put the TCP on its reference at t = 0
(:func:`tcp_inverse_kinematics` on the robot-only control plant).

It sits below both the diagram builder (``msea_drake.scenes.arm.diagram``,
which re-exports both names) and the Meshcat framing
(``msea_drake.scenes.arm.visualization``), which both need it.
"""

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.multibody.tree import JacobianWrtVariable

from msea_drake.scenes.arm.scenario import ArmScenario
from msea_drake.scenes.arm.world import ArmSceneConfig, make_arm_control_plant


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
    """The ArmSceneConfig of a scenario; q(0) puts the TCP on its reference."""
    section = scenario.scene
    reference = scenario.reference
    robot = scenario.robot.model_config()
    control = make_arm_control_plant(robot)
    q0 = tcp_inverse_kinematics(control, reference.position_m(0.0), reference.orientation_rpy_rad)
    return ArmSceneConfig(
        robot=robot,
        plant=MultibodyPlantConfig(
            time_step=scenario.robot.control_period_s,
            contact_model=contact_model or section.contact_model,
            discrete_contact_approximation=section.discrete_contact_approximation,
            use_sampled_output_ports=False,
        ),
        robot_initial_position_rad=tuple(q0),
        human_path=section.human_path,
        human_hold_stiffness_N_per_m=section.human_hold_stiffness_N_per_m,
        hunt_crossley_dissipation_s_per_m=section.hunt_crossley_dissipation_s_per_m,
        friction_coefficient=section.friction_coefficient,
        robot_resolution_hint_m=section.robot_resolution_hint_m,
        human_resolution_hint_m=section.human_resolution_hint_m,
        table_size_m=section.table_size_m,
        table_center_xy_m=section.table_center_xy_m,
        human_parts=section.human_parts,
        sensor_broadphase_distance_m=section.sensor_broadphase_distance_m,
        human_table_contact=section.human_table_contact,
    )
