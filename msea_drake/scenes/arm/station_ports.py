"""The arm station's port contract: :class:`StationPorts`.

What the controller side of the arm may read and write (the table in
``msea_drake.scenes.arm.station``). It lives apart from the station so that a
controller whose world runs elsewhere imports the contract without the
world's builder (plant, person, sensor).
"""

import dataclasses

from pydrake.systems.framework import InputPort, OutputPort

#: The contract's outputs that every station has, as named in
#: :class:`StationPorts` (``bubble_shape``: a depth camera's only).
OUTPUT_NAMES = ("robot_state", "range_m", "range_valid", "closest_pairs", "interaction_force_N")


@dataclasses.dataclass(frozen=True)
class StationPorts:
    """The arm station's port contract (module doc), as Drake ports and data.

    Whatever offers these, a simulated station or a bridge to another
    process, can be driven by the arm's controller side.

    Attributes:
        joint_torque: input, n joint torques (N m).
        robot_state: [q, v] (2 n).
        range_m: N range readings (m).
        range_valid: N validity flags.
        closest_pairs: N rows of ``CLOSEST_PAIR_FIELDS``.
        bubble_shape: 2 N perceived [C_r, phi] per obstacle, or None.
        interaction_force_N: F_I (3), world.
        robot_geometries: per sensor robot geometry, in its index order:
            (robot body name, X_BG its pose in that body's frame).
        body_regions: per obstacle its ISO/TS 15066 body region.
    """

    joint_torque: InputPort
    robot_state: OutputPort
    range_m: OutputPort
    range_valid: OutputPort
    closest_pairs: OutputPort
    bubble_shape: OutputPort | None
    interaction_force_N: OutputPort
    robot_geometries: tuple
    body_regions: tuple

    @property
    def num_obstacles(self) -> int:
        """N, the obstacles the sensor reports."""
        return len(self.body_regions)
