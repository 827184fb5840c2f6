"""Obstacle "safety bubble" d_O, eq. (10) and Remark 4.

Eq. (10) of the paper (Section III.C) scales a minimum bubble dbar_O > 0 by
monotonically increasing gains K with min K = 1:

    d_O = K_m(m_O) K_C(C_r) K_a sin(phi - pi/2) K_s(k_O) K_v(xdot) K_t(T_s) dbar_O

with every input held over a sensor period [t_h, t_h + T_s) (sample-and-hold;
this function is pure, so held inputs give a held output).

DEVIATION (meeting angle, interpretation.md "Safety metric"): the literal
angle term K_a sin(phi - pi/2) = -K_a cos(phi) vanishes for a shear impact
(phi = pi/2) and turns negative below pi/2, which would give d_O < dbar_O (even
d_O < 0) and contradict the paper's own requirement min K = 1. It is replaced
by the factor 1 + (K_a - 1) max(0, -cos phi): K_a for a frontal impact
(phi = pi), 1 for a shear one (phi = pi/2) and for diverging motion.

Default gains (interpretation.md), each monotone non-decreasing with minimum 1;
an unset obstacle property (None) gives a gain of exactly 1:

* K_v = 1 + max(v, 0) / v_ref (speed_reference_m_per_s, default 1 m/s).
  Moving apart (v < 0) gives 1.
* K_t = 1 + T_s / T_ref (sample_period_reference_s, default 0.1 s).
* K_m = 1 + m_O / (m_O + m_ref). Chosen from the paper's impulse argument
  (Section III.C, S = (1 + K_r) mu xdot with mu = m_R m_O / (m_R + m_O)):
  with m_ref = the robot's effective mass m_R, m_O / (m_O + m_R) = mu / m_R is
  the impulse relative to hitting an immovable obstacle. K_m therefore grows
  from 1 (massless obstacle) towards 2 (immovable one) and stays bounded.
* K_C = 1 + C_r / C_ref: "increase d_O directly proportional to the obstacle's
  shape curvature" (Section III.C). Default C_ref = 100 1/m, so an edge of
  1 cm radius doubles the bubble (a chosen default, not from the paper).
* K_s = sqrt(1 + k_O / k_ref): in a transient contact the peak force at a given
  speed is F = v sqrt(mu k) (ISO/TS 15066 Annex A, see
  docs/parameters.md), so the bubble grows with sqrt(k).
  Default k_ref = 1e5 N/m (100 N/mm, the order of the stiffest body regions).

The gains are methods of ``ObstacleBubbleParams``; to use other K functions,
subclass it and override ``speed_gain``, ``sample_period_gain``,
``mass_gain``, ``curvature_gain``, ``stiffness_gain`` or
``meeting_angle_gain``. ``obstacle_bubble_m`` raises results below 1 to 1 (so
d_O >= dbar_O always holds) and rejects non-finite ones. The gains must be
pure functions of the params and their argument: K_t and the gain of the
default meeting angle are computed once per params object and T_s.

Runtime faults degrade to the safe side with finite output: a NaN or infinite
closing speed is replaced by ``unknown_closing_speed_m_per_s`` (default 3 m/s,
the largest robot-obstacle closing speed of the Section V scenario: robot
2 m/s plus obstacle 1 m/s), and a NaN or infinite meeting angle by a frontal
impact (phi = pi, the largest angle factor).
"""

import dataclasses
import functools
import math

from msea_drake.core.iso15066 import BODY_REGION_MODELS
from msea_drake.core.validation import (
    require_choice,
    require_finite,
    require_in_range,
    require_non_negative,
    require_positive,
)

# ISO/TS 15066:2016 body-region parameters (Annex A, Tables A.2/A.3):
# region: (effective spring constant k in N/m, effective mass m_H in kg), every
# region of the package's one table (msea_drake.core.iso15066, where the
# sources are cited), including those without a transient force limit.
ISO_TS_15066_BODY_REGIONS = BODY_REGION_MODELS


def _optional_non_negative(name: str, value: float | None) -> float | None:
    return None if value is None else require_non_negative(name, value)


@dataclasses.dataclass(frozen=True)
class ObstacleBubbleParams:
    """Parameters of the obstacle bubble, eq. (10).

    Attributes:
        nominal_bubble_m: dbar_O, the minimum bubble size, in m (> 0). Also the
            bubble used when no obstacle is perceived (Remark 4).
            Default 0.05 m (interpretation.md).
        speed_reference_m_per_s: v_ref of K_v, in m/s (> 0). Default 1.
        sample_period_reference_s: T_ref of K_t, in s (> 0). Default 0.1.
        obstacle_mass_kg: m_O, in kg (>= 0), or None (K_m = 1).
        mass_reference_kg: m_ref of K_m: the robot's effective mass at the
            contact, in kg (> 0). Default 1 kg (m_R of Section V).
        obstacle_curvature_per_m: C_r, local shape curvature of the possible
            contact area, in 1/m (>= 0), or None (K_C = 1).
        curvature_reference_per_m: C_ref of K_C, in 1/m (> 0). Default 100.
        obstacle_stiffness_n_per_m: k_O, in N/m (>= 0), or None (K_s = 1).
        stiffness_reference_n_per_m: k_ref of K_s, in N/m (> 0). Default 1e5.
        frontal_impact_gain: K_a, the angle gain of a frontal impact (>= 1).
            Default 1 (no angle dependence).
        default_meeting_angle_rad: phi used when the caller gives none, in rad
            (finite). Default pi (frontal, the worst case).
        unknown_closing_speed_m_per_s: closing speed assumed when the given one
            is NaN or infinite, in m/s (>= 0). Default 3 m/s.
    """

    nominal_bubble_m: float = 0.05
    speed_reference_m_per_s: float = 1.0
    sample_period_reference_s: float = 0.1
    obstacle_mass_kg: float | None = None
    mass_reference_kg: float = 1.0
    obstacle_curvature_per_m: float | None = None
    curvature_reference_per_m: float = 100.0
    obstacle_stiffness_n_per_m: float | None = None
    stiffness_reference_n_per_m: float = 1.0e5
    frontal_impact_gain: float = 1.0
    default_meeting_angle_rad: float = math.pi
    unknown_closing_speed_m_per_s: float = 3.0

    def __post_init__(self) -> None:
        checks = {
            "nominal_bubble_m": require_positive,
            "speed_reference_m_per_s": require_positive,
            "sample_period_reference_s": require_positive,
            "obstacle_mass_kg": _optional_non_negative,
            "mass_reference_kg": require_positive,
            "obstacle_curvature_per_m": _optional_non_negative,
            "curvature_reference_per_m": require_positive,
            "obstacle_stiffness_n_per_m": _optional_non_negative,
            "stiffness_reference_n_per_m": require_positive,
            "default_meeting_angle_rad": require_finite,
            "unknown_closing_speed_m_per_s": require_non_negative,
        }
        for name, check in checks.items():
            object.__setattr__(self, name, check(name, getattr(self, name)))
        object.__setattr__(
            self,
            "frontal_impact_gain",
            require_in_range("frontal_impact_gain", self.frontal_impact_gain, 1.0, math.inf),
        )

    @classmethod
    def for_body_region(cls, region: str, **overrides: float) -> "ObstacleBubbleParams":
        """Parameters for a human body region of ISO/TS 15066 (Annex A).

        Sets ``obstacle_stiffness_n_per_m`` and ``obstacle_mass_kg`` from
        ``ISO_TS_15066_BODY_REGIONS``; every other field keeps its default
        unless given in ``overrides``.

        Args:
            region: a key of ``ISO_TS_15066_BODY_REGIONS``, e.g. "hand".
            **overrides: any other ``ObstacleBubbleParams`` field.

        Raises:
            ValueError: for an unknown region or a bad override.
        """
        require_choice("region", region, tuple(ISO_TS_15066_BODY_REGIONS))
        stiffness_n_per_m, mass_kg = ISO_TS_15066_BODY_REGIONS[region]
        fields = {
            "obstacle_stiffness_n_per_m": stiffness_n_per_m,
            "obstacle_mass_kg": mass_kg,
            **overrides,
        }
        return cls(**fields)

    def speed_gain(self, closing_speed_m_per_s: float) -> float:
        """K_v = 1 + max(v, 0) / v_ref for a finite closing speed v in m/s."""
        if closing_speed_m_per_s <= 0.0:
            return 1.0
        return 1.0 + closing_speed_m_per_s / self.speed_reference_m_per_s

    def sample_period_gain(self, sample_period_s: float) -> float:
        """K_t = 1 + T_s / T_ref for a sensor period T_s >= 0 in s."""
        return 1.0 + sample_period_s / self.sample_period_reference_s

    def mass_gain(self) -> float:
        """K_m = 1 + m_O / (m_O + m_ref) (1 if m_O is None)."""
        if self.obstacle_mass_kg is None:
            return 1.0
        return 1.0 + self.obstacle_mass_kg / (self.obstacle_mass_kg + self.mass_reference_kg)

    def curvature_gain(self) -> float:
        """K_C = 1 + C_r / C_ref (1 if C_r is None)."""
        if self.obstacle_curvature_per_m is None:
            return 1.0
        return 1.0 + self.obstacle_curvature_per_m / self.curvature_reference_per_m

    def stiffness_gain(self) -> float:
        """K_s = sqrt(1 + k_O / k_ref) (1 if k_O is None)."""
        if self.obstacle_stiffness_n_per_m is None:
            return 1.0
        return math.sqrt(1.0 + self.obstacle_stiffness_n_per_m / self.stiffness_reference_n_per_m)

    def meeting_angle_gain(self, meeting_angle_rad: float) -> float:
        """1 + (K_a - 1) max(0, -cos phi) for a finite phi in rad (DEVIATION).

        Replaces the literal K_a sin(phi - pi/2) of eq. (10); see the module
        docstring.
        """
        frontal_share = -math.cos(meeting_angle_rad)
        if frontal_share <= 0.0:
            return 1.0
        return 1.0 + (self.frontal_impact_gain - 1.0) * frontal_share

    @functools.cached_property
    def _constant_gain(self) -> float:
        # K_m K_C K_s dbar_O does not change during a run; computed once per
        # params object (cached_property writes the instance __dict__, which a
        # frozen dataclass allows).
        return (
            _checked_gain("mass_gain", self.mass_gain())
            * _checked_gain("curvature_gain", self.curvature_gain())
            * _checked_gain("stiffness_gain", self.stiffness_gain())
            * self.nominal_bubble_m
        )


def _checked_gain(name: str, gain: float) -> float:
    """Enforces min K = 1 of eq. (10) on a (possibly user-overridden) gain."""
    if gain >= 1.0 and gain != math.inf:
        return gain
    if gain < 1.0:
        return 1.0
    raise ValueError(
        f"{name} = {gain!r} is not allowed: an ObstacleBubbleParams gain must return"
        " a finite number (>= 1)"
    )


def nominal_obstacle_bubble_m(params: ObstacleBubbleParams) -> float:
    """d_O when no obstacle is perceived (d_P <= d_S): dbar_O, Remark 4.

    Remark 4 sets every parameter of eq. (10) to its nominal value, i.e. every
    K to its minimum 1 (interpretation.md: "d_O takes its nominal value
    dbar_O").

    Args:
        params: bubble parameters.

    Returns:
        dbar_O in m.
    """
    return params.nominal_bubble_m


def obstacle_bubble_m(
    closing_speed_m_per_s: float,
    sample_period_s: float,
    params: ObstacleBubbleParams,
    meeting_angle_rad: float | None = None,
) -> float:
    """Obstacle bubble size d_O of eq. (10) for a perceived obstacle.

    Args:
        closing_speed_m_per_s: relative closing speed xdot (positive when the
            gap shrinks), in m/s. NaN or infinite: the documented worst case
            ``params.unknown_closing_speed_m_per_s``.
        sample_period_s: T_s, the exteroceptive sensor's period, in s (finite,
            >= 0).
        params: bubble parameters.
        meeting_angle_rad: phi, the angle between the two motion directions,
            in rad; None uses ``params.default_meeting_angle_rad``, NaN or
            infinite a frontal impact (pi).

    Returns:
        d_O in m: finite and >= dbar_O, non-decreasing in the closing speed
        and in T_s.

    Raises:
        ValueError: if ``sample_period_s`` is negative or not finite (it is
            configuration, not a measurement), or a user-overridden gain
            returns a non-finite value.
    """
    if not math.isfinite(closing_speed_m_per_s):
        closing_speed_m_per_s = params.unknown_closing_speed_m_per_s
    speed_gain = params.speed_gain(closing_speed_m_per_s)
    if not (speed_gain >= 1.0 and speed_gain != math.inf):
        speed_gain = _checked_gain("speed_gain", speed_gain)
    if meeting_angle_rad is None:
        # K_t and the default angle's gain are fixed for a params object and
        # T_s: checked and computed once (the metric calls this every tick).
        fixed = params.__dict__.get(_FIXED_GAINS)
        if fixed is None or fixed[0] != sample_period_s:
            fixed = _fixed_gains(params, sample_period_s)
        return params._constant_gain * speed_gain * fixed[1] * fixed[2]
    _check_sample_period(sample_period_s)
    if not math.isfinite(meeting_angle_rad):
        meeting_angle_rad = math.pi
    return (
        params._constant_gain
        * speed_gain
        * _checked_gain("sample_period_gain", params.sample_period_gain(sample_period_s))
        * _checked_gain("meeting_angle_gain", params.meeting_angle_gain(meeting_angle_rad))
    )


#: Where :func:`obstacle_bubble_m` keeps (T_s, K_t, default angle gain) of
#: the last T_s in a params object's ``__dict__`` (one tuple, replaced whole).
_FIXED_GAINS = "_fixed_gains_of_last_period"


def _check_sample_period(sample_period_s: float) -> None:
    if not 0.0 <= sample_period_s < math.inf:
        raise ValueError(
            f"sample_period_s = {sample_period_s!r} is out of range: it must be a"
            " finite number >= 0"
        )


def _fixed_gains(params: ObstacleBubbleParams, sample_period_s: float) -> tuple:
    """(T_s, K_t, K_a of the default angle), checked, stored in ``params``."""
    _check_sample_period(sample_period_s)
    angle_rad = params.default_meeting_angle_rad
    fixed = (
        sample_period_s,
        _checked_gain("sample_period_gain", params.sample_period_gain(sample_period_s)),
        _checked_gain("meeting_angle_gain", params.meeting_angle_gain(angle_rad)),
    )
    params.__dict__[_FIXED_GAINS] = fixed
    return fixed
