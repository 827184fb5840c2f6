"""Scalar impedance-control laws of the paper, eqs. (4)-(6), (12), (13), (20), (21).

All functions work on one motion direction: ``error_m`` is x_V - x_R, the
virtual-spring elongation, and ``velocity_m_per_s`` is xdot_R. The same
functions serve an n-DOF arm applied along one task-space direction with the
effective mass along it (see ``msea_drake.core.params``), which is why nothing
here is named for 1-DOF.

The paper's energy laws (12) and (20) switch between the nominal stiffness and
the energy-capped one by testing E_tot. Following
``docs/interpretation.md`` the test uses the *nominal* stiffness
(testing with the applied k would toggle every tick) and the capped stiffness
is clipped to [0, k_nominal]; where the kinetic energy alone exceeds the limit
the spring is switched off (k = 0).
"""

import math
import sys

_LARGEST_FINITE = sys.float_info.max

# Below this speed (m/s) the power law (21) cannot be evaluated (P_c -> 0 as
# v -> 0 anyway, so no damping correction is needed there).
_MIN_SPEED_FOR_POWER_LAW_M_PER_S = 1e-9


def impedance_force_N(
    stiffness_N_per_m: float,
    damping_N_s_per_m: float,
    error_m: float,
    velocity_m_per_s: float,
) -> float:
    """Impedance-control force, eq. (4): F_C = k (x_V - x_R) - b xdot_R.

    Args:
        stiffness_N_per_m: k.
        damping_N_s_per_m: b.
        error_m: x_V - x_R.
        velocity_m_per_s: xdot_R.

    Returns:
        F_C in N; finite for any input: an overflowing force saturates at the
        largest float (the caller clips it to F_m) and a NaN one (e.g. a NaN
        measurement, or inf - inf) is 0, no force.
    """
    force_N = stiffness_N_per_m * error_m - damping_N_s_per_m * velocity_m_per_s
    if math.isfinite(force_N):
        return force_N
    return _saturated(force_N)


def _saturated(value: float) -> float:
    """+-inf -> +-largest float, NaN -> 0 (the safe side of a force or energy)."""
    if value != value:
        return 0.0
    return math.copysign(_LARGEST_FINITE, value)


def total_energy_J(
    mass_kg: float, stiffness_N_per_m: float, error_m: float, velocity_m_per_s: float
) -> float:
    """Total energy of the robot and virtual spring, eq. (5), in J.

    Saturates at the largest finite float instead of overflowing; NaN for a
    NaN input is reported as that largest value (unknown energy: assume the
    worst).
    """
    energy_J = 0.5 * mass_kg * velocity_m_per_s * velocity_m_per_s + 0.5 * stiffness_N_per_m * (
        error_m * error_m
    )
    if math.isfinite(energy_J):
        return energy_J
    return _LARGEST_FINITE


def controller_power_W(force_N: float, velocity_m_per_s: float) -> float:
    """Controller output power, eq. (6): P_c = F_C xdot_R, in W."""
    return force_N * velocity_m_per_s


def energy_limited_stiffness_N_per_m(
    nominal_stiffness_N_per_m: float,
    energy_limit_J: float,
    mass_kg: float,
    error_m: float,
    velocity_m_per_s: float,
) -> float:
    """Energy-capped stiffness, eq. (12) (Stage I) and eq. (20) (Stage III).

    Args:
        nominal_stiffness_N_per_m: k_M (Stage I) or k_0 (Stage III, SEA).
        energy_limit_J: E_max (Stage I) or E_SAFE (Stage III, SEA).
        mass_kg: m_R (or the effective mass along the direction).
        error_m: x_V - x_R.
        velocity_m_per_s: xdot_R.

    Returns:
        k in [0, nominal] such that E_tot(k) <= energy_limit whenever the
        kinetic energy alone is below the limit; 0 (no spring) when the
        error or the velocity is NaN.
    """
    if error_m != error_m or velocity_m_per_s != velocity_m_per_s:
        return 0.0
    kinetic_J = 0.5 * mass_kg * velocity_m_per_s * velocity_m_per_s
    spring_sq_m2 = error_m * error_m
    if kinetic_J + 0.5 * nominal_stiffness_N_per_m * spring_sq_m2 <= energy_limit_J:
        return nominal_stiffness_N_per_m
    # E_tot(k_nominal) > limit implies spring_sq_m2 > 0 or kinetic > limit.
    if kinetic_J >= energy_limit_J or spring_sq_m2 <= 0.0:
        return 0.0
    capped = 2.0 * (energy_limit_J - kinetic_J) / spring_sq_m2
    return min(max(capped, 0.0), nominal_stiffness_N_per_m)


def critical_damping_N_s_per_m(mass_kg: float, stiffness_N_per_m: float) -> float:
    """Critical damping b = 2 sqrt(m k), eq. (13), in N s/m.

    Evaluated as 2 sqrt(m) sqrt(k), so that an m k beyond the float range
    (an effective mass m_u ~ 1e308 kg along a near-singular arm axis) does
    not overflow to +inf; where even that exceeds the largest float (m and k
    both ~ 1e308) b saturates there. Finite for finite m >= 0, k.
    """
    damping = 2.0 * (math.sqrt(mass_kg) * math.sqrt(max(stiffness_N_per_m, 0.0)))
    if damping <= _LARGEST_FINITE:
        return damping
    return _LARGEST_FINITE


def power_limited_damping_N_s_per_m(
    mass_kg: float,
    stiffness_N_per_m: float,
    power_limit_W: float,
    error_m: float,
    velocity_m_per_s: float,
    max_damping_N_s_per_m: float = math.inf,
) -> float:
    """Power-limited damping, eq. (21).

    Starts from critical damping; if the controller power P_c (eq. 6) would
    exceed the limit, chooses b so that P_c equals it exactly. The result is
    never below critical damping (so never negative), except where the upper
    clip ``max_damping_N_s_per_m`` is lower; the power limit then holds only
    when k (x_V - x_R) xdot_R - P <= b_max xdot_R^2. With the energy cap
    k e^2 <= 2 E this needs at most b = k E / (2 P) (Section V Stage III:
    100 N s/m, far below m_R / T_R = 1000 N s/m).

    Args:
        mass_kg: m_R.
        stiffness_N_per_m: the k applied in the same tick.
        power_limit_W: P_SAFE (Stage III) or the SEA power limit.
        error_m: x_V - x_R.
        velocity_m_per_s: xdot_R.
        max_damping_N_s_per_m: upper clip, e.g. the discrete-time stability
            bound m / T_R.

    Returns:
        b in N s/m: finite for finite inputs (an overflowing k (x_V - x_R)
        xdot_R saturates b at the largest float, more damping, the safe
        side), never NaN.
    """
    damping = critical_damping_N_s_per_m(mass_kg, stiffness_N_per_m)
    velocity_sq = velocity_m_per_s * velocity_m_per_s
    if velocity_sq > _MIN_SPEED_FOR_POWER_LAW_M_PER_S**2:
        spring_power_W = stiffness_N_per_m * error_m * velocity_m_per_s
        if spring_power_W - damping * velocity_sq > power_limit_W:
            damping = (spring_power_W - power_limit_W) / velocity_sq
            if not damping <= _LARGEST_FINITE:
                damping = _LARGEST_FINITE  # +inf (an overflowed spring power)
    return min(damping, max_damping_N_s_per_m)


def tracking_damping_N_s_per_m(
    stiffness_N_per_m: float,
    error_m: float,
    velocity_m_per_s: float,
    desired_force_N: float,
    saturation_N_s_per_m: float,
) -> float:
    """Stage II damping that realises a planned force, eq. (18) with Remark 7.

    b_raw = (k (x_V - x_R) - F_Cp) / xdot_R makes eq. (4) produce the planned
    force F_Cp. Remark 7's hyperbolic-tangent saturation is read as
    b = b_sat tanh(max(b_raw, 0) / b_sat): it is smooth, never negative and
    never above b_sat. For xdot_R ~ 0 with k (x_V - x_R) > F_Cp, b_raw
    diverges and the saturation gives b_sat; a negative b_raw (e.g. moving
    away from the obstacle) gives b = 0: damping never pushes.

    Args:
        stiffness_N_per_m: k from eq. (17).
        error_m: x_V - x_R.
        velocity_m_per_s: xdot_R.
        desired_force_N: F_Cp(t_k) from eq. (16).
        saturation_N_s_per_m: b_sat > 0.

    Returns:
        b in [0, b_sat]; b_sat when b_raw is NaN.
    """
    numerator_N = stiffness_N_per_m * error_m - desired_force_N
    if abs(velocity_m_per_s) < _MIN_SPEED_FOR_POWER_LAW_M_PER_S:
        raw = math.inf if numerator_N > 0.0 else 0.0
    else:
        raw = numerator_N / velocity_m_per_s
    if raw != raw:
        # NaN (a NaN input, or inf / inf): brake as hard as Remark 7 allows.
        return saturation_N_s_per_m
    if raw <= 0.0:
        return 0.0
    if raw == math.inf:
        return saturation_N_s_per_m
    return saturation_N_s_per_m * math.tanh(raw / saturation_N_s_per_m)


def residual_braking_damping_N_s_per_m(
    mass_kg: float,
    velocity_m_per_s: float,
    safe_energy_J: float,
    available_distance_m: float,
    max_force_N: float,
    speed_limit_m_per_s: float = math.inf,
) -> float:
    """Stage II's damping once its braking profile is over (or was never made).

    An extension (docs/interpretation.md, "Stage II after its profile"): the
    eq. (14)-(16) profile is planned once, at the Stage II entry, from that
    tick's D and E. When D was wrong (a stale estimate reads as "adjacent",
    the critical obstacle changes) the profile can end with the robot still
    closing in with more than E_SAFE of kinetic energy, and eq. (18) with
    F_Cp = 0 and k = 0 (eq. 20 switches the spring off above E_SAFE) gives
    b = 0: the robot coasts into the person. This keeps braking instead: the
    constant deceleration a that brings the speed along u to the E_SAFE
    speed v_s = sqrt(2 E_SAFE / m_u) within the available distance D,
    a = (v^2 - v_s^2) / (2 D), at most F_m,u / m_u (and all of it when D <= 0),
    as the damping b = m_u a / v of eq. (4).

    Args:
        mass_kg: m_u > 0 (kg).
        velocity_m_per_s: v along u (m/s), positive toward the obstacle.
        safe_energy_J: E_SAFE > 0 (J).
        available_distance_m: D = dbar - d_O (m), the metric's; <= 0 or
            NaN: brake at F_m,u; +inf: nothing ahead, no braking.
        max_force_N: F_m,u > 0 (N).
        speed_limit_m_per_s: v_c > 0 (m/s), the contact speed limit
            (``MseaParams.contact_speed_limit_m_per_s``): the target speed is
            min(v_s, v_c); +inf: v_s alone, as above.

    Returns:
        b >= 0 (N s/m); 0 when the robot moves away or is no faster than
        the target speed.
    """
    if not velocity_m_per_s > 0.0:
        return 0.0
    speed_sq = velocity_m_per_s * velocity_m_per_s
    safe_speed_sq = min(2.0 * safe_energy_J / mass_kg, speed_limit_m_per_s * speed_limit_m_per_s)
    if speed_sq <= safe_speed_sq:
        return 0.0
    max_deceleration = max_force_N / mass_kg
    if available_distance_m > 0.0:
        # +inf (nothing perceived ahead): no deceleration is needed.
        needed = (speed_sq - safe_speed_sq) / (2.0 * available_distance_m)
        deceleration = min(needed, max_deceleration)
    else:
        deceleration = max_deceleration  # no room, or NaN: the safe side
    return mass_kg * deceleration / velocity_m_per_s
