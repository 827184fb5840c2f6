"""The arm station's port contract as LCM messages, and their checks.

Three channels carry the seam of ``msea_drake.scenes.arm.station`` between
processes:

- ``PANDA_STATUS`` (``lcmt_panda_status``, from the robot): q, v, the
  commanded torque and the external torque (the contact forces' joint
  torques; a real Panda reports its estimate), encoded by Drake's ``PandaStatusSender`` with
  ``num_joints`` set to the arm's joints (a 6-joint arm uses the same
  messages) and published by Drake's ``LcmPublisherSystem`` (its C++
  serializer). ``utime`` is the robot's (the simulation's) time.
- ``PANDA_COMMAND`` (``lcmt_panda_command``, to the robot): torque mode
  (``control_mode_expected = kTorque``), encoded by ``PandaCommandSender``,
  as drake-franka-driver reads them. ``utime`` echoes the status the
  command answers.
- ``MSEA_PERCEPTION`` (``lcmt_drake_signal``, from the perception): the
  station's sensor outputs and the force on the person, as named values
  (``coord``): per obstacle ``<name>.range_m``, ``<name>.range_valid``, its
  closest pair (``<name>.gap_m``, ``<name>.normal_x`` ...,
  ``CLOSEST_PAIR_FIELDS``) and, from a depth camera, ``<name>.curvature``
  and ``<name>.meeting_angle``; then ``interaction_force_{x,y,z}_N``. The
  names are the layout: a receiver checks them against the layout it
  expects (:func:`perception_coordinates`) and refuses any other.

The receiving side decodes with the message's Python class and checks it
before any of it reaches Drake (Drake's Panda receivers assert sizes and
modes, and a failed assertion ends the process): sizes, modes,
finiteness, limits and time. A refused message returns the reason, which a
loop counts in its faults.
"""

import numpy as np
from drake import lcmt_drake_signal, lcmt_panda_command, lcmt_panda_status
from pydrake.manipulation import PandaCommandSender, PandaControlMode, PandaStatusSender
from pydrake.systems.framework import TriggerType

from msea_drake.hardware.channels import (  # noqa: F401 (re-exported)
    COMMAND_CHANNEL,
    DEFAULT_EXPIRE_S,
    DEFAULT_MAX_COMMAND_AGE_S,
    PERCEPTION_CHANNEL,
    STATUS_CHANNEL,
)
from msea_drake.systems.range_sensor import CLOSEST_PAIR_FIELDS

_TORQUE_MODE = int(PandaControlMode.kTorque)


def perception_coordinates(obstacle_names, bubble_shape: bool) -> tuple[str, ...]:
    """The ``coord`` names of a perception message, in order (module doc).

    Args:
        obstacle_names: the obstacles' names, in the sensor's order.
        bubble_shape: whether the message carries a perceived bubble shape.
    """
    names = []
    for obstacle in obstacle_names:
        names += [f"{obstacle}.range_m", f"{obstacle}.range_valid"]
        names += [f"{obstacle}.{field}" for field in CLOSEST_PAIR_FIELDS]
        if bubble_shape:
            names += [f"{obstacle}.curvature", f"{obstacle}.meeting_angle"]
    return (*names, "interaction_force_x_N", "interaction_force_y_N", "interaction_force_z_N")


class PerceptionCodec:
    """Packs the station's sensor outputs into ``lcmt_drake_signal`` and back.

    Args:
        obstacle_names: the obstacles' names, in the sensor's order.
        bubble_shape: whether a perceived bubble shape is carried.
    """

    def __init__(self, obstacle_names, bubble_shape: bool):
        self.obstacle_names = tuple(obstacle_names)
        self.bubble_shape = bool(bubble_shape)
        self.coordinates = perception_coordinates(self.obstacle_names, self.bubble_shape)
        self._count = len(self.obstacle_names)
        self._pair = len(CLOSEST_PAIR_FIELDS)
        self._row = 2 + self._pair + (2 if self.bubble_shape else 0)

    def encode(
        self, utime: int, range_m, range_valid, closest_pairs, bubble_shape, force_N
    ) -> lcmt_drake_signal:
        """The message for one sample (arrays as the station's ports give them)."""
        count, pair = self._count, self._pair
        pairs = np.asarray(closest_pairs, dtype=float).reshape(count, pair)
        rows = [
            np.concatenate(([range_m[i], range_valid[i]], pairs[i]))
            if not self.bubble_shape
            else np.concatenate(
                ([range_m[i], range_valid[i]], pairs[i], bubble_shape[2 * i : 2 * i + 2])
            )
            for i in range(count)
        ]
        values = np.concatenate([*rows, np.asarray(force_N, dtype=float)])
        message = lcmt_drake_signal()
        message.timestamp = int(utime)
        message.dim = len(self.coordinates)
        message.val = values.tolist()
        message.coord = list(self.coordinates)
        return message

    def decode(self, data: bytes):
        """(values by port, None) or (None, the reason it was refused).

        The values are the station's port values (``range_m``,
        ``range_valid``, ``closest_pairs``, ``bubble_shape`` when carried,
        ``interaction_force_N``) and the message's ``timestamp`` (us).
        Non-finite readings are kept: the estimator and the task controller
        have their own safe handling
        of them (a NaN range is a missing sample). Refused: another layout,
        a size that does not match, or a non-finite force (the FSM would
        read it as contact; the loop keeps the last good sample instead).
        """
        message = decode_or_none(lcmt_drake_signal, data)
        if message is None:
            return None, "perception garbage"
        if message.dim != len(self.coordinates) or len(message.val) != message.dim:
            return None, "perception size"
        if tuple(message.coord) != self.coordinates:
            return None, "perception layout"
        values = np.asarray(message.val, dtype=float)
        count, pair, row = self._count, self._pair, self._row
        table = values[: count * row].reshape(count, row)
        force = values[count * row :]
        if not np.isfinite(force).all():
            return None, "perception force not finite"
        ports = {
            "timestamp": int(message.timestamp),
            "range_m": table[:, 0].copy(),
            "range_valid": table[:, 1].copy(),
            "closest_pairs": table[:, 2 : 2 + pair].reshape(-1).copy(),
            "interaction_force_N": force.copy(),
        }
        if self.bubble_shape:
            ports["bubble_shape"] = table[:, 2 + pair :].reshape(-1).copy()
        return ports, None


def add_status_publisher(
    builder, lcm, num_joints: int, state_port, torque_port, external_torque_port=None
):
    """Drake's ``PandaStatusSender`` and an LCM publisher of ``PANDA_STATUS``.

    The publisher publishes only when forced (``ForcedPublish``), once per
    tick of the loop that owns it; ``utime`` is the Context's time.

    Args:
        builder: the robot side's builder.
        lcm: the DrakeLcm.
        num_joints: n.
        state_port: [q, v] (2 n).
        torque_port: the commanded joint torque applied (n).
        external_torque_port: the joint torques of the contact forces on the
            robot (n), or None (zeros).

    Returns:
        The LcmPublisherSystem.
    """
    from pydrake.systems.lcm import LcmPublisherSystem
    from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer

    sender = builder.AddNamedSystem("panda_status_sender", PandaStatusSender(num_joints=num_joints))
    split = builder.AddNamedSystem("panda_status_split", Demultiplexer([num_joints, num_joints]))
    builder.Connect(state_port, split.get_input_port())
    zero = builder.AddNamedSystem(
        "panda_status_zero", ConstantVectorSource(np.zeros(num_joints))
    ).get_output_port()
    builder.Connect(split.get_output_port(0), sender.GetInputPort("position_measured"))
    builder.Connect(split.get_output_port(1), sender.GetInputPort("velocity_measured"))
    builder.Connect(torque_port, sender.GetInputPort("torque_commanded"))
    builder.Connect(torque_port, sender.GetInputPort("torque_measured"))
    for name in ("position_commanded", "velocity_commanded", "acceleration_commanded"):
        builder.Connect(zero, sender.GetInputPort(name))
    builder.Connect(
        external_torque_port if external_torque_port is not None else zero,
        sender.GetInputPort("torque_external"),
    )
    publisher = builder.AddNamedSystem(
        "panda_status_publisher",
        LcmPublisherSystem.Make(
            STATUS_CHANNEL,
            lcmt_panda_status,
            lcm,
            use_cpp_serializer=True,
            publish_triggers={TriggerType.kForced},
        ),
    )
    builder.Connect(sender.get_output_port(), publisher.get_input_port())
    return publisher


def add_command_publisher(builder, lcm, num_joints: int, torque_port):
    """Drake's ``PandaCommandSender`` (torque mode) and a ``PANDA_COMMAND`` publisher.

    Published only when forced, once per answered status; ``utime`` is the
    Context's time, which the loop keeps at the status's time.

    Returns:
        The LcmPublisherSystem.
    """
    from pydrake.systems.lcm import LcmPublisherSystem

    sender = builder.AddNamedSystem(
        "panda_command_sender",
        PandaCommandSender(num_joints=num_joints, control_mode=PandaControlMode.kTorque),
    )
    builder.Connect(torque_port, sender.get_input_port())
    publisher = builder.AddNamedSystem(
        "panda_command_publisher",
        LcmPublisherSystem.Make(
            COMMAND_CHANNEL,
            lcmt_panda_command,
            lcm,
            use_cpp_serializer=True,
            publish_triggers={TriggerType.kForced},
        ),
    )
    builder.Connect(sender.get_output_port(), publisher.get_input_port())
    return publisher


def decode_status(data: bytes, num_joints: int, last_utime: int | None):
    """(utime, [q, v], None) or (None, None, the reason the status was refused).

    Decoded with Drake's Python class of the message and checked before
    anything reaches Drake: bytes that are no status, another joint count
    or array size, a non-finite q or v, a utime before the last accepted one
    (an old status), or equal to it ("status repeated": a robot that sends
    its status again, e.g. while it waits for a controller, is not a fault).
    """
    message = decode_or_none(lcmt_panda_status, data)
    if message is None:
        return None, None, "status garbage"
    n = int(num_joints)
    if message.num_joints != n:
        return None, None, "status num_joints"
    if len(message.joint_position) != n or len(message.joint_velocity) != n:
        return None, None, "status size"
    state = np.array((*message.joint_position, *message.joint_velocity), dtype=float)
    if not np.isfinite(state).all():
        return None, None, "status not finite"
    if last_utime is not None and message.utime == last_utime:
        return None, None, "status repeated"
    if last_utime is not None and message.utime < last_utime:
        return None, None, "status old utime"
    return int(message.utime), state, None


def decode_command(data: bytes, num_joints: int, torque_limits_N_m):
    """(utime, torque, None) or (None, None, the reason the command was refused).

    Refused: bytes that are no command, another control mode than torque,
    position or velocity entries, a torque of another size, a non-finite
    torque or one beyond the effort limits (a controller that sends it is
    broken: the robot brakes instead of clamping it).
    """
    message = decode_or_none(lcmt_panda_command, data)
    if message is None:
        return None, None, "command garbage"
    if message.control_mode_expected != _TORQUE_MODE:
        return None, None, "command mode"
    n = int(num_joints)
    if message.num_joint_torque != n or len(message.joint_torque) != n:
        return None, None, "command size"
    if message.num_joint_position != 0 or message.num_joint_velocity != 0:
        return None, None, "command size"
    torque = np.asarray(message.joint_torque, dtype=float)
    if not np.isfinite(torque).all():
        return None, None, "command not finite"
    if np.any(np.abs(torque) > np.asarray(torque_limits_N_m) * (1.0 + 1e-9)):
        return None, None, "command beyond the effort limits"
    return int(message.utime), torque, None


def decode_or_none(message_class, data: bytes):
    """The decoded message, or None when the bytes are not one (garbage)."""
    try:
        return message_class.decode(data)
    except (ValueError, RuntimeError, TypeError, IndexError, KeyError, UnicodeDecodeError):
        return None


def handle_all(lcm, timeout_ms: int = 0) -> int:
    """Handles every message waiting on ``lcm``; returns how many.

    Waits up to ``timeout_ms`` for the first. A loop that handled one
    message per tick would fall behind a 1 kHz status and perception stream
    and the kernel would drop what overflows its socket buffer.
    """
    handled = lcm.HandleSubscriptions(timeout_ms)
    while handled and (more := lcm.HandleSubscriptions(0)):
        handled += more
    return handled
