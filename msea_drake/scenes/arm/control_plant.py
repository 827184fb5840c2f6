"""The controller's robot-only plant: :class:`ArmControlPlant`, :func:`make_arm_control_plant`.

The plant a controller evaluates M(q), Jacobians and gravity on (as
RussTedrake/manipulation's station does), built from the same ``robot``
section as the scene's arm. Moved from ``msea_drake.scenes.arm.world``,
which re-exports them.
"""

import dataclasses
import functools

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex

from msea_drake.robots.model import RobotModel, RobotModelConfig, add_robot_model, robot_model_info


@dataclasses.dataclass(frozen=True)
class ArmControlPlant:
    """The robot-only plant a controller evaluates its model on.

    Attributes:
        plant: A finalized continuous MultibodyPlant with only the arm
            (welded like in the scene, no geometry).
        robot_model: The arm's model instance.
        tcp_frame: The TCP frame (``robot.tcp_frame``, or the frame at
            ``robot.tcp_offset_m`` from it).
        torque_limits_N_m: tau_max (n,) (N m): ``robot.torque_limits_N_m``
            or the actuators' effort limits.
        info: What else the model says (joints, limits, home posture).
    """

    plant: MultibodyPlant
    robot_model: ModelInstanceIndex
    tcp_frame: Frame
    torque_limits_N_m: tuple[float, ...]
    info: RobotModel


@functools.lru_cache(maxsize=16)
def make_arm_control_plant(robot: RobotModelConfig = RobotModelConfig()) -> ArmControlPlant:
    """Builds the controller's robot-only plant (M(q), Jacobians, gravity).

    Built from the same ``robot`` section as the scene's arm (the same model
    file, base pose and limits), once per section: the result is cached and
    shared (a finalized plant is read-only; each user makes its own
    Context).

    Args:
        robot: The ``robot`` section (default: our Panda at the origin).

    Returns:
        The plant and its handles. Use its own Context; Drake's C++
        ``InverseDynamicsController`` accepts it as the robot model too.

    Raises:
        ValueError: naming the ``robot.*`` key the model contradicts.
    """
    plant = MultibodyPlant(time_step=0.0)
    # No SceneGraph: collision geometry is not read, so nothing to convert.
    robot_model = add_robot_model(plant, dataclasses.replace(robot, collision="as_is"))
    plant.Finalize()
    info = robot_model_info(plant, robot_model, robot)
    return ArmControlPlant(
        plant=plant,
        robot_model=robot_model,
        tcp_frame=info.tcp_frame,
        torque_limits_N_m=tuple(float(value) for value in info.torque_limits_N_m),
        info=info,
    )
