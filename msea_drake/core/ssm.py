"""Speed and separation monitoring (SSM): the allowed robot speed and a speed governor.

The SSM baseline of ISO/TS 15066 (clause 5.5.4) keeps the separation distance
D between robot and human at or above the protective separation distance
S_p(v_r) of :func:`msea_drake.core.iso15066.protective_separation_distance_m`.
With the constant-speed, constant-deceleration closed form

    S_p(v) = v^2 / (2 a) + (T_r + v_h / a) v + v_h T_r + C + Z_d + Z_r,

S_p is a quadratic in the robot speed v, increasing for v >= 0, so D >= S_p(v)
holds exactly for v <= v_allowed(D) with (the stable root of the quadratic)

    v_allowed = -2 c / (b + sqrt(b^2 - 2 c / a)),
    b = T_r + v_h / a,  c = v_h T_r + C + Z_d + Z_r - D,

and v_allowed = 0 once c >= 0 (the human is already within S_p(0)).

:class:`SpeedSeparationGovernor` turns this into a reference-speed governor:
a virtual reference x_G follows the commanded reference x_V, but its speed
towards the human is clipped to v_allowed at every control tick, so an
impedance controller tracking x_G instead of x_V moves no faster than SSM
allows. Following v_allowed never asks for more deceleration than a: along a
closing approach dv_allowed/dt = -(v_h + v) / (T_r + (v_h + v) / a) > -a.
Moving away from the human is not limited (only by ``max_speed_m_per_s``).

Faults degrade to the safe side: a NaN or infinite separation gives
v_allowed = 0, a NaN human speed the ISO 13855 reaching speed (2 m/s).
"""

import dataclasses
import math
from typing import NamedTuple

from msea_drake.core.iso15066 import (
    HUMAN_REACHING_SPEED_M_PER_S,
    protective_separation_distance_m,
)
from msea_drake.core.validation import require_non_negative, require_positive


@dataclasses.dataclass(frozen=True)
class SsmParams:
    """Parameters of the SSM closed form and the governor.

    Attributes:
        reaction_time_s: T_r, detection to braking onset (s), >= 0. Default
            0.1 s (a chosen value: a 20 ms sensor period plus controller and
            safety-stop latency).
        deceleration_m_per_s2: a, the braking deceleration the robot
            guarantees (m/s^2), > 0. Default 10 (a chosen, conservative
            fraction of Section V's a_m = 100 m/s^2).
        intrusion_distance_m: C (m), >= 0. Default 0 (the distance is measured
            to the body itself).
        sensor_uncertainty_m: Z_d (m), >= 0. Default 0.015 (3 sigma of the
            5 mm range noise).
        robot_uncertainty_m: Z_r (m), >= 0. Default 0.
        max_speed_m_per_s: speed limit of the virtual reference in any
            direction (m/s), > 0. Default 10 (no limit in Section V).
        control_period_s: the governor's tick (s), > 0. Default 1 ms (T_R).
    """

    reaction_time_s: float = 0.1
    deceleration_m_per_s2: float = 10.0
    intrusion_distance_m: float = 0.0
    sensor_uncertainty_m: float = 0.015
    robot_uncertainty_m: float = 0.0
    max_speed_m_per_s: float = 10.0
    control_period_s: float = 1e-3

    def __post_init__(self):
        require_non_negative("reaction_time_s", self.reaction_time_s)
        require_positive("deceleration_m_per_s2", self.deceleration_m_per_s2)
        require_non_negative("intrusion_distance_m", self.intrusion_distance_m)
        require_non_negative("sensor_uncertainty_m", self.sensor_uncertainty_m)
        require_non_negative("robot_uncertainty_m", self.robot_uncertainty_m)
        require_positive("max_speed_m_per_s", self.max_speed_m_per_s)
        require_positive("control_period_s", self.control_period_s)

    @property
    def margin_m(self) -> float:
        """C + Z_d + Z_r in m."""
        return self.intrusion_distance_m + self.sensor_uncertainty_m + self.robot_uncertainty_m


def _safe_human_speed(human_speed_m_per_s: float) -> float:
    if not math.isfinite(human_speed_m_per_s):
        return HUMAN_REACHING_SPEED_M_PER_S
    return max(human_speed_m_per_s, 0.0)


def protective_distance_m(
    robot_speed_m_per_s: float, human_speed_m_per_s: float, params: SsmParams
) -> float:
    """S_p(v_r) with the parameters of ``params`` (m); see the module docstring."""
    return protective_separation_distance_m(
        robot_speed_m_per_s,
        _safe_human_speed(human_speed_m_per_s),
        params.reaction_time_s,
        params.deceleration_m_per_s2,
        params.intrusion_distance_m,
        params.sensor_uncertainty_m,
        params.robot_uncertainty_m,
    )


def allowed_robot_speed_m_per_s(
    separation_m: float, human_speed_m_per_s: float, params: SsmParams
) -> float:
    """The largest robot speed v >= 0 towards the human with S_p(v) <= D.

    Args:
        separation_m: D, the estimated separation distance (m), e.g. the
            3-sigma estimate d_S of eq. (11). NaN or infinite: 0 is returned.
        human_speed_m_per_s: v_h towards the robot (m/s); negative counts as
            0, NaN as 2 m/s (ISO 13855, the worst case).
        params: the SSM parameters.

    Returns:
        v_allowed in m/s, >= 0 and finite (capped at ``max_speed_m_per_s``).
    """
    if not math.isfinite(separation_m):
        return 0.0
    v_h = _safe_human_speed(human_speed_m_per_s)
    a = params.deceleration_m_per_s2
    b = params.reaction_time_s + v_h / a
    c = v_h * params.reaction_time_s + params.margin_m - separation_m
    if c >= 0.0:
        return 0.0
    # -2c / (b + sqrt(b^2 - 2c/a)): the positive root, without cancellation.
    speed = -2.0 * c / (b + math.sqrt(b * b - 2.0 * c / a))
    return min(speed, params.max_speed_m_per_s)


class GovernorState(NamedTuple):
    """State of the speed governor.

    Attributes:
        position_m: x_G, the governed (virtual) reference (m).
        speed_m_per_s: its velocity over the last tick (m/s), signed.
        allowed_speed_m_per_s: v_allowed used in the last tick (m/s).
    """

    position_m: float
    speed_m_per_s: float
    allowed_speed_m_per_s: float


class SpeedSeparationGovernor:
    """A virtual reference that follows x_V at no more than the SSM-allowed speed.

    ``step`` moves x_G towards the commanded reference x_V by at most
    ``max_speed_m_per_s * T`` and, in the direction of the human, by at most
    ``v_allowed(D, v_h) * T`` (T the control period).

    Args:
        params: the SSM parameters (None: the defaults).
    """

    def __init__(self, params: SsmParams | None = None):
        self.params = SsmParams() if params is None else params

    def initial_state(self, position_m: float = 0.0) -> GovernorState:
        """At rest at ``position_m`` (m), with no allowed speed yet."""
        return GovernorState(float(position_m), 0.0, 0.0)

    def step(
        self,
        state: GovernorState,
        reference_position_m: float,
        separation_m: float,
        human_speed_m_per_s: float,
        direction_to_human: float = 1.0,
    ) -> GovernorState:
        """One control tick.

        Args:
            state: the previous state.
            reference_position_m: x_V now (m); NaN holds x_G.
            separation_m: D, the separation estimate (m); NaN or inf stops
                the approach (v_allowed = 0).
            human_speed_m_per_s: v_h towards the robot (m/s).
            direction_to_human: +1 if the human lies towards +x, -1 towards -x.

        Returns:
            The new state: x_G, its speed and the v_allowed applied.
        """
        params = self.params
        period_s = params.control_period_s
        allowed = allowed_robot_speed_m_per_s(separation_m, human_speed_m_per_s, params)
        if math.isfinite(reference_position_m):
            speed = (reference_position_m - state.position_m) / period_s
        else:
            speed = 0.0
        limit = params.max_speed_m_per_s
        speed = min(max(speed, -limit), limit)
        sign = 1.0 if direction_to_human >= 0.0 else -1.0
        approach = sign * speed
        if approach > allowed:
            speed = sign * allowed
        return GovernorState(state.position_m + speed * period_s, speed, allowed)
