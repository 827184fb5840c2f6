"""Joint angles that put the TCP at a pose: :func:`tcp_inverse_kinematics`.

Damped least squares on the robot-only control plant
(``msea_drake.scenes.arm.control_plant``), used for q(0) (the TCP on its
reference at t = 0) by the scene, the controller side, the pre-run checks
and the model-derived gains. It sits below all of them, since it needs only
the control plant.
"""

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.multibody.tree import JacobianWrtVariable

__all__ = ["tcp_inverse_kinematics", "tcp_path_postures"]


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


def tcp_path_postures(control_plant, reference, times_s) -> list:
    """The joint angles along a reference, each IK seeded from the last one reached.

    The pre-run checks' waypoints and the model-derived gains' postures: the
    first from the robot's home posture, each next from the posture before
    (so the chain keeps its branch), and from the home again when that
    misses (the chain lost the branch).

    Args:
        control_plant: an ``ArmControlPlant``.
        reference: a ``CartesianReference`` (``position_m(t)``,
            ``orientation_rpy_rad``).
        times_s: the times (s) of the postures.

    Returns:
        (t (s), p_ref (m), q (rad) or the ValueError of a pose out of reach)
        per time.
    """
    home = control_plant.info.home_position_rad
    rpy = reference.orientation_rpy_rad
    postures = []
    seed = home
    for time_s in times_s:
        position = reference.position_m(float(time_s))
        try:
            q = tcp_inverse_kinematics(control_plant, position, rpy, seed)
        except ValueError as error:
            if seed is home:
                postures.append((float(time_s), position, error))
                continue
            try:
                q = tcp_inverse_kinematics(control_plant, position, rpy, home)
            except ValueError as error:
                postures.append((float(time_s), position, error))
                continue
        postures.append((float(time_s), position, q))
        seed = q
    return postures
