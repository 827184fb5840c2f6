"""The contact axis: what the laws need to know about one approach direction.

The paper's laws are written for one direction of motion. On an n-DOF robot
that direction is u, the unit vector from the robot's closest point towards
an obstacle; the controller and the FSM's metric receive, every tick and per
obstacle, the robot's quantities projected on u (``msea_drake.core.projection``
computes them for an arm; on the paper's slider u = +x and the projection is
the identity). This module fixes their layout, shared by the scene's
projection, the StageFsm and the TankImpedanceController.
"""

from typing import NamedTuple


class ContactAxis(NamedTuple):
    """The robot's state projected on one contact axis u.

    Attributes:
        effective_mass_kg: m_u = 1 / (J_u M^-1 J_u^T) (kg); m_R on the slider.
        max_force_N: F_m,u = min_i tau_max,i / |J_u,i| (N); F_m on the slider.
        position_m: robot position along u (m). Any origin: only its change
            over one tick is used (the tank's exact work, eq. 22).
        velocity_m_per_s: robot velocity along u (m/s), positive towards the
            obstacle.
        reference_position_m: the reference x_V along u (m), same origin as
            ``position_m``.
    """

    effective_mass_kg: float
    max_force_N: float
    position_m: float
    velocity_m_per_s: float
    reference_position_m: float


#: Layout of one obstacle's row in a ``contact_axes`` port.
AXIS_FIELDS = ContactAxis._fields
#: Floats per obstacle in a ``contact_axes`` port.
AXIS_SIZE = len(AXIS_FIELDS)
