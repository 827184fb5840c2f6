"""Power and force limiting (PFL): the approach speed capped at ISO/TS 15066's transient speed.

What a cobot's "power and force limiting" mode does, in the form of Haddadin
et al.'s Safe Motion Unit (the speed at which the body region in reach may
be hit): along the contact axis u the robot's approach speed is kept at or
below the permissible transient contact speed of ISO/TS 15066 Annex A for the
body region of the obstacle in reach,

    v_max = f F_T / sqrt(mu k),   mu = m_u m_H / (m_u + m_H)      (eqs. A.3, A.6)

with F_T, k and m_H the region's transient force limit, stiffness and
effective mass (``msea_drake.core.iso15066``), m_u the robot's effective mass
along u of this tick (``msea_drake.core.projection``) and f a safety
fraction (1: the ISO limit itself). A contact at relative speed v_max
transfers F_T^2 / (2 k), the energy at the force limit (eq. A.2). The
robot's own approach speed is capped, v_cap = v_max (``relative_speed``
False, the default); eq. A.6's speed is the relative one, so with
``relative_speed`` True v_cap = max(v_max - v_h, 0), v_h = max(closing
speed - xdot_R, 0) the human's speed towards the robot (as in SSM; NaN: the
ISO 13855 reaching speed, 2 m/s, so the robot stops).

Elsewhere PFL is the nominal impedance (IC's gains, eq. 4): it adds only the
cap. Every tick:

1. F = k_0 (x_V - x_R) - b_0 xdot_R;
2. F <= max(m_u (v_cap - xdot_R) / T_R, -F_m,u): the approach speed after
   the tick is at most v_cap (one-tick dead-beat, the model of eq. 1 along
   u); beyond it the robot brakes with up to F_m,u;
3. |F| <= F_m,u.

Which region: the scene's obstacles each stand for a body region (the arm's
hand and forearm, or the parts of a whole-body person); ``regions`` holds
them in the scene's obstacle order, and the tick's ``obstacle_index`` (the
FSM's critical obstacle, the one u points to, ``ControllerInput``) picks
one. An obstacle without a region (None, or an index past the tuple's end
when it is empty) is not capped: nominal impedance. Moving away from the
obstacle is never limited.
"""

import dataclasses
import math

from msea_drake.core import laws, tank
from msea_drake.core.controllers import (
    NO_STAGE,
    ControllerInput,
    ControllerState,
    ControlOutput,
    trusted_inputs,
)
from msea_drake.core.iso15066 import (
    HUMAN_REACHING_SPEED_M_PER_S,
    BodyRegion,
    max_transient_speed_m_per_s,
    reduced_mass_kg,
)
from msea_drake.core.params import ImpedanceGains, RobotLimits
from msea_drake.core.validation import require_in_range


@dataclasses.dataclass(frozen=True)
class PflParams:
    """What PFL adds to IC's impedance.

    Attributes:
        force_limit_fraction: f in (0, 1]: the cap uses f F_T (1: the
            region's ISO/TS 15066 transient limit itself; a cobot
            integrator may keep a margin below it).
        relative_speed: False (default): the cap is on the robot's own
            approach speed, as a cobot's speed limit is (and eq. A.6 for a
            person at rest); True: on the relative speed of eq. A.6, the
            estimated human speed v_h taken off the robot's. Not the
            default: v_h is the slope of a line fit to noisy ranges (3 sigma
            0.19 m/s on the arm), and on the arm the cap then fell to 0 at
            noise peaks and braked at F_m,u (measured: -247 N steps every few
            tens of ms in free motion with f = 0.25).
    """

    force_limit_fraction: float = 1.0
    relative_speed: bool = False

    def __post_init__(self):
        require_in_range(
            "pfl.force_limit_fraction", self.force_limit_fraction, 0.0, 1.0, low_inclusive=False
        )
        if not isinstance(self.relative_speed, bool):
            raise ValueError(
                f"pfl.relative_speed = {self.relative_speed!r} is not allowed: it must be "
                "true or false"
            )


def pfl_speed_limit_m_per_s(
    region: BodyRegion, effective_mass_kg: float, force_limit_fraction: float = 1.0
) -> float:
    """v_max = f F_T / sqrt(mu k) for a region hit by the mass m_u (module doc).

    Args:
        region: the body region (F_T, k, m_H).
        effective_mass_kg: m_u (kg), > 0.
        force_limit_fraction: f in (0, 1].

    Returns:
        v_max (m/s).
    """
    mu = reduced_mass_kg(region.effective_mass_kg, effective_mass_kg)
    return max_transient_speed_m_per_s(
        force_limit_fraction * region.transient_force_limit_N, mu, region.stiffness_N_per_m
    )


class PflController:
    """IC's impedance with the approach speed along u capped at v_max (module doc).

    Args:
        robot: T_R (the dead-beat cap's tick).
        gains: k_0, b_0 (IC's).
        params: the fraction f and the relative-speed choice.
        regions: the body region of each obstacle, in the scene's order
            (None: that obstacle is not capped). An index past the end uses
            the last entry; an empty tuple caps nothing.

    Raises:
        ValueError: for a wrong type.
    """

    #: No stages, but the FSM's decision is read: the closing speed (v_h)
    #: and the critical obstacle (its region).
    has_stages = False
    has_tank = False
    reads_decision = True

    def __init__(
        self,
        robot: RobotLimits,
        gains: ImpedanceGains = ImpedanceGains(),
        params: PflParams = PflParams(),
        regions: tuple = (),
    ):
        if not isinstance(robot, RobotLimits):
            raise ValueError(f"robot = {robot!r} is not allowed: it must be a RobotLimits")
        if not isinstance(gains, ImpedanceGains):
            raise ValueError(f"gains = {gains!r} is not allowed: it must be an ImpedanceGains")
        if not isinstance(params, PflParams):
            raise ValueError(f"params = {params!r} is not allowed: it must be a PflParams")
        regions = tuple(regions)
        if not all(region is None or isinstance(region, BodyRegion) for region in regions):
            raise ValueError(
                f"regions = {regions!r} is not allowed: each must be a BodyRegion or None"
            )
        self.robot = robot
        self.gains = gains
        self.params = params
        self.regions = regions

    def initial_state(self) -> ControllerState:
        """The nominal stiffness, no force."""
        return ControllerState(
            stiffness_N_per_m=self.gains.stiffness_N_per_m,
            damping_N_s_per_m=self.gains.damping_N_s_per_m,
        )

    def region_of(self, obstacle_index) -> BodyRegion | None:
        """The region of an obstacle index (None: not capped)."""
        if not self.regions:
            return None
        if not (isinstance(obstacle_index, int) and obstacle_index >= 0):
            # A bad index: the most restrictive region of the scene.
            known = [region for region in self.regions if region is not None]
            return min(known, key=lambda r: r.transient_force_limit_N, default=None)
        return self.regions[min(obstacle_index, len(self.regions) - 1)]

    def speed_cap_m_per_s(self, inputs: ControllerInput) -> float:
        """v_cap of this tick (m/s): inf without a region (module doc)."""
        region = self.region_of(inputs.obstacle_index)
        if region is None:
            return math.inf
        limit = pfl_speed_limit_m_per_s(
            region, inputs.effective_mass_kg, self.params.force_limit_fraction
        )
        if not self.params.relative_speed:
            return limit
        if math.isfinite(inputs.closing_speed_m_per_s):
            human_speed = max(inputs.closing_speed_m_per_s - inputs.velocity_m_per_s, 0.0)
        else:
            human_speed = HUMAN_REACHING_SPEED_M_PER_S
        return max(limit - human_speed, 0.0)

    def step(
        self, state: ControllerState, inputs: ControllerInput
    ) -> tuple[ControllerState, ControlOutput]:
        """One control tick; returns (new state, output)."""
        stiffness = self.gains.stiffness_N_per_m
        damping = self.gains.damping_N_s_per_m
        if not trusted_inputs(inputs):
            new = state._replace(force_N=0.0, initialized=1.0)
            return new, ControlOutput(0.0, stiffness, damping, 0.0, 0.0, 0.0)
        mass = inputs.effective_mass_kg
        velocity = inputs.velocity_m_per_s
        if math.isfinite(inputs.reference_position_m):
            error = inputs.reference_position_m - inputs.position_m
        else:
            error = 0.0  # no trustworthy target: pure damping, as IC
        force = laws.impedance_force_N(stiffness, damping, error, velocity)
        cap_m_per_s = self.speed_cap_m_per_s(inputs)
        if math.isfinite(cap_m_per_s):
            cap_N = max(
                mass * (cap_m_per_s - velocity) / self.robot.control_period_s,
                -inputs.max_force_N,
            )
            force = min(force, cap_N)
        force = min(max(force, -inputs.max_force_N), inputs.max_force_N)
        new = state._replace(
            stage=float(NO_STAGE),
            force_N=force,
            stiffness_N_per_m=stiffness,
            damping_N_s_per_m=damping,
            position_m=inputs.position_m,
            initialized=1.0,
        )
        return new, ControlOutput(
            force,
            stiffness,
            damping,
            laws.total_energy_J(mass, stiffness, error, velocity),
            tank.finite_product(force, velocity),
            0.0,
        )
