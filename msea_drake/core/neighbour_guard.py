"""The neighbour guard: a speed limit towards the obstacles that are not critical.

The paper's robot meets one obstacle, and its laws act along that
obstacle's axis u (eqs. 12-20). An arm near a person has several parts in
reach at once (a hand and a forearm, or a whole body). The FSM picks one
critical obstacle per tick, and MSEA's law acts along its u only. A second
part close by, on a nearly parallel axis, can then be hit by the motion the
law commands along the first.

Measured on a six-joint arm of the shipped scenarios (docs/interpretation.md,
"Several parts in reach", names it), before the guard: the forearm was
touched at 3.234 s (Stage III, the forearm critical), the hand 4 mm away
along an axis 25-40 degrees off the forearm's. The forearm released, and
the Stage III law's force along the forearm's u (20-23 N, eq. (20)'s E_SAFE
spring on a 4 cm axis error) accelerated the arm from 0.14 to 0.28 m/s into
the hand, 60 ms after the first touch: MSEA's closing speed at contact was
0.47 x IC's, against the claim's 0.5.

The guard is a damper on excess approach speed towards every other
obstacle i within reach, in Stages II and III only (Stage I is the paper's
free motion):

    v_allow,i = v_touch + max(g_i, 0) / t_approach
    F_i = min(m_u,i max(v_i - v_allow,i, 0) / t_response, F_m,u,i)   (N, >= 0)
    tau_guard = - sum_i F_i J_u,i^T

with g_i the sensed gap (m) of obstacle i (only where g_i < ``range_m``),
v_i the robot's approach speed of its closest point C_i along u_i (m/s,
approach positive), m_u,i, F_m,u,i and J_u,i of the projection
(``msea_drake.core.projection``). F_i pushes C_i away from obstacle i, and
only while the approach is faster than allowed, so its power is
-F_i v_i <= 0: it only removes energy, never adds any. It has no spring,
so it holds back no lag that a later stage would release (a first guard
that removed the task torque's acceleration towards the neighbour did, and
broke eq. (20)'s Stage III bound on the default arm; docs/robots.md). The torque
is not decoupled from the critical axis: along u it acts as an external
damping of the law's model (eq. 1), so the law's force and the tank's
account (eq. 22) are the law's own.

The press limit (``limit_press``). The damper bounds a speed, not a force:
an arm that rests on a second part of the person can press it as hard as
the task and posture torques push. Measured where two parts touch at once
(a hand and a forearm under one link; the whole-body search's clamp trial,
docs/campaigns.md), the critical part alternated between the two every
0.1 s, and while the forearm was critical the hand carried 85 N against the
20-24 N of eq. (20)'s Stage III bound. So for every other obstacle i whose
sensed gap is at most ``touch_gap_m`` (touching), the command's press on it
along u_i,

    P_i = m_u,i J_u,i M^-1 tau_net     (N; tau_net: the command less the
                                         bias and gravity compensation)

is capped at eq. (20)'s steady bound sqrt(2 k_0 E_i) (E_i = E_SAFE, or the
keep-out energy of a keep-out part): tau -= max(P_i - limit_i, 0) J_u,i^T,
which lowers P_i by exactly its excess (m_u,i J_u,i M^-1 J_u,i^T = 1). The
parts are capped one after the other in obstacle order; where two touching
axes couple, a later cap can raise an earlier press by the coupling (not
iterated: at most a few touching parts). It only ever removes a press
toward a touching part: it adds no force away from one.

An extension of the paper, which has one obstacle: docs/interpretation.md,
"Several parts in reach: the neighbour guard (extension)".
"""

import dataclasses
import math

from msea_drake.core.validation import require_in_range


@dataclasses.dataclass(frozen=True)
class NeighbourGuardParams:
    """The guard's speed limit and its response (module doc).

    Attributes:
        enabled: False: no guard (the paper's laws alone).
        range_m: only obstacles whose sensed gap is below it (m), in
            [0, 1]; 0.1: the 10 cm within which the claims judge a near
            approach.
        touch_speed_m_per_s: v_touch (m/s), in [0, 2]: the approach speed
            allowed at contact; 0.05: below MSEA's own braked touches on the
            shipped arms (0.10-0.17 m/s).
        approach_time_s: t_approach (s), in (0, 10]: the allowed speed grows
            by 1 m/s per t_approach of gap; 0.1: 1.05 m/s at 10 cm (no limit
            at the edge of the range), 0.15 m/s at 1 cm.
        response_time_s: t_response (s), in (0, 1]: the damper removes the
            excess speed in about this time (m_u / t_response N s/m); it must
            be at least the control period (checked where the period is
            known): the one-tick update of m v' = -m v / t is stable for
            t > T_R / 2. 0.005 s: 5 ticks at 1 kHz.
        limit_press: cap the command's press on every other touching part
            at eq. (20)'s steady bound (module doc, "The press limit").
        touch_gap_m: the sensed gap (m), in [0, 0.05], at or below which a
            part counts as touching for the press limit; 0.002: the gap of
            a resting contact on the shipped scenes is 0 to -10 mm.
    """

    enabled: bool = True
    range_m: float = 0.1
    touch_speed_m_per_s: float = 0.05
    approach_time_s: float = 0.1
    response_time_s: float = 0.005
    limit_press: bool = True
    touch_gap_m: float = 0.002

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ValueError(f"enabled = {self.enabled!r} is not allowed: it must be true or false")
        require_in_range("range_m", self.range_m, 0.0, 1.0)
        require_in_range("touch_speed_m_per_s", self.touch_speed_m_per_s, 0.0, 2.0)
        require_in_range("approach_time_s", self.approach_time_s, 0.0, 10.0, low_inclusive=False)
        require_in_range("response_time_s", self.response_time_s, 0.0, 1.0, low_inclusive=False)
        if not isinstance(self.limit_press, bool):
            raise ValueError(
                f"limit_press = {self.limit_press!r} is not allowed: it must be true or false"
            )
        require_in_range("touch_gap_m", self.touch_gap_m, 0.0, 0.05)


def allowed_approach_speed_m_per_s(gap_m: float, params: NeighbourGuardParams) -> float:
    """v_allow = v_touch + max(g, 0) / t_approach (m/s) (module doc).

    Args:
        gap_m: the sensed gap g (m); <= 0 (touching): v_touch.
        params: the guard's parameters.
    """
    return params.touch_speed_m_per_s + max(gap_m, 0.0) / params.approach_time_s


def neighbour_guard_force_N(
    gap_m: float,
    approach_speed_m_per_s: float,
    effective_mass_kg: float,
    max_force_N: float,
    params: NeighbourGuardParams,
) -> float:
    """F_i (N, >= 0): the force against the approach towards a non-critical obstacle.

    Zero outside the range, at or below the allowed speed, and where the
    force would not be finite (no torque is better than an unbounded one;
    the task controller's fault handling sees a non-finite state itself).

    Args:
        gap_m: g_i (m).
        approach_speed_m_per_s: v_i (m/s), approach positive.
        effective_mass_kg: m_u,i (kg), >= 0.
        max_force_N: F_m,u,i (N), the bound of F_i (infinite or NaN: none).
        params: the guard's parameters.

    Returns:
        min(m_u,i max(v_i - v_allow,i, 0) / t_response, F_m,u,i), or 0.
    """
    if not (gap_m < params.range_m):  # False for NaN too
        return 0.0
    excess = approach_speed_m_per_s - allowed_approach_speed_m_per_s(gap_m, params)
    if not excess > 0.0:
        return 0.0
    force = effective_mass_kg * excess / params.response_time_s
    if not math.isfinite(force):
        return 0.0
    if max_force_N >= 0.0:  # False for NaN: then the force alone
        force = min(force, max_force_N)
    return max(force, 0.0)


def press_limit_N(contact_stiffness_N_per_m: float, energy_J: float) -> float:
    """Eq. (20)'s steady force bound sqrt(2 k_0 E) (N): the spring k_0 holding E.

    Args:
        contact_stiffness_N_per_m: k_0 (N/m), >= 0.
        energy_J: E_SAFE, or a keep-out part's energy (J), >= 0.
    """
    return math.sqrt(2.0 * contact_stiffness_N_per_m * energy_J)


def press_excess_N(gap_m: float, press_N: float, limit_N: float, params: NeighbourGuardParams):
    """How far the command's press on a non-critical part exceeds its limit (N, >= 0).

    Args:
        gap_m: the part's sensed gap g_i (m).
        press_N: P_i (N), the command's force toward the part along u_i.
        limit_N: its bound (``press_limit_N``).
        params: the guard's parameters.

    Returns:
        P_i - limit_i where the part touches (g_i <= ``touch_gap_m``), the
        limit is on and the press exceeds it; else 0 (also for a NaN or an
        infinite excess: no torque is better than an unbounded one).
    """
    if not params.limit_press or not gap_m <= params.touch_gap_m:
        return 0.0
    excess = press_N - limit_N
    if not 0.0 < excess < math.inf:
        return 0.0
    return excess
