"""ObstaclePathSource: drives an obstacle along a prescribed path.

Drake has no kinematic bodies: an obstacle is a body on its own joint(s),
driven by the plant's implicit PD (``drake:controller_gains`` on its
actuator) toward a desired state. This source computes that desired state
from an analytic path, one plant step ahead (see the class).
"""

import math
from typing import Protocol

from pydrake.systems.framework import BasicVector, Context, LeafSystem

from msea_drake.core.validation import require_finite, require_non_negative


class ObstaclePath(Protocol):
    """A prescribed obstacle path x_O(t) with its exact derivative."""

    def position_m(self, time_s: float) -> float:
        """x_O(t) (m), the x of the obstacle's left face."""
        ...

    def velocity_m_per_s(self, time_s: float) -> float:
        """xdot_O(t) (m/s)."""
        ...


class ObstaclePathSource(LeafSystem):
    """Desired obstacle joint state for the plant's implicit PD.

    Output port ``desired_state``: [q_O,d (m), qdot_O,d (m/s)] =
    [x_O(t + lookahead) - x_ref, xdot_O(t + lookahead)], computed analytically
    from the path. The lookahead (one plant step) compensates the discrete PD,
    which drives the state at t_{n+1} toward the desired value read at t_n.
    """

    def __init__(
        self,
        path: ObstaclePath,
        lookahead_s: float,
        joint_reference_position_m: float,
    ) -> None:
        """Builds the source.

        Args:
            path: The prescribed path x_O(t).
            lookahead_s: Time (s) the output leads the path, >= 0 (use the
                plant time step).
            joint_reference_position_m: x_ref (m), with q_O = x_O - x_ref.

        Raises:
            ValueError: If a parameter is out of range or the path is not
                finite at t = 0.
        """
        super().__init__()
        self._path = path
        self._lookahead_s = require_non_negative("lookahead_s", lookahead_s)
        self._reference_m = require_finite("joint_reference_position_m", joint_reference_position_m)
        require_finite("path.position_m(0)", path.position_m(0.0))
        require_finite("path.velocity_m_per_s(0)", path.velocity_m_per_s(0.0))
        self.DeclareVectorOutputPort(
            "desired_state",
            2,
            self._calc_desired_state,
            prerequisites_of_calc={self.time_ticket()},
        )

    @property
    def path(self) -> ObstaclePath:
        """The prescribed path x_O(t)."""
        return self._path

    def _calc_desired_state(self, context: Context, output: BasicVector) -> None:
        time_s = context.get_time() + self._lookahead_s
        position_m = float(self._path.position_m(time_s))
        velocity_m_per_s = float(self._path.velocity_m_per_s(time_s))
        if not (math.isfinite(position_m) and math.isfinite(velocity_m_per_s)):
            # A non-finite target would make the plant's PD, hence the whole
            # simulation, NaN; that is a bug in the user's path, not a fault
            # to ride through.
            raise RuntimeError(
                f"obstacle path is not finite at t = {time_s!r} s: "
                f"x_O = {position_m!r}, xdot_O = {velocity_m_per_s!r}"
            )
        output.SetAtIndex(0, position_m - self._reference_m)
        output.SetAtIndex(1, velocity_m_per_s)
