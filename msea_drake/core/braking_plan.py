"""Stage II braking plan: the trapezoid force profile of eqs. (14)-(16).

At Stage II entry (time t_0) the robot has to dissipate
dE = E_tot - E_SAFE (eq. 14) within the available distance D = dbar - d_O
(``docs/interpretation.md``). The controller follows a
jerk-limited trapezoid of deceleration (Fig. 6, eq. 16)::

    decel(tau) = decel_0 + j_m tau            0    <= tau < dt1
               = a*                           dt1  <= tau < dt1 + dt2
               = a* - j_m (tau - dt1 - dt2)   ...  <= tau <= T

and F_Cp(tau) = -m_R decel(tau), where decel_0 = -F_Cp0 / m_R continues the
force applied just before entry. a* is a deceleration magnitude (the sign of
eq. 15 conflicts with eq. 16, the interpretation fixes a* >= 0). When the robot
already decelerates harder than a* the first ramp runs downwards (slope -j_m);
eq. (16) only writes the upward case.

Two ways to pick a* and the plateau dt2:

- ``"exact"`` (default): the force can only remove kinetic energy, so the
  target end speed is v_end = sqrt(max(v0^2 - 2 dE / m, 0)). a* and dt2 are
  chosen so that the profile removes exactly v0 - v_end and covers exactly D
  (bisection on a*: the covered distance decreases monotonically with a*).
  One exception: when the deceleration already applied at entry, ramped
  down at j_m, removes more than v0 - v_end by itself, the plan is that ramp
  and removes more speed than asked (the safe side; the eq. 18 damping never
  turns negative, so the robot is not pushed backwards).
  If D is too short even at the largest feasible a* (<= a_m), the shortest
  profile is used; if D is longer than needed, the plateau stretches.
- ``"literal"``: eq. (15), a* = (dE - F_Cp0 d_d / 2) / (m (D - d_a - d_d)) with
  d_a, d_d the distances covered during the two ramps, solved by fixed-point
  iteration, and the plateau then covers D - d_a - d_d.
"""

import math
from typing import NamedTuple

from msea_drake.core.validation import require_choice

BRAKING_PLAN_MODES = ("exact", "literal")

_BISECTION_ITERATIONS = 60
_LITERAL_ITERATIONS = 20


class BrakingPlan(NamedTuple):
    """A trapezoid deceleration profile, eq. (16). Times are from entry t_0.

    Attributes:
        initial_deceleration_m_per_s2: decel_0 = -F_Cp0 / m_R.
        plateau_deceleration_m_per_s2: a* >= 0.
        ramp_up_s: dt1.
        plateau_s: dt2.
        ramp_down_s: dt3 = a* / j_m.
        jerk_m_per_s3: j_m.
    """

    initial_deceleration_m_per_s2: float
    plateau_deceleration_m_per_s2: float
    ramp_up_s: float
    plateau_s: float
    ramp_down_s: float
    jerk_m_per_s3: float

    @property
    def duration_s(self) -> float:
        """The complete braking time T = dt1 + dt2 + dt3 (eq. 14)."""
        return self.ramp_up_s + self.plateau_s + self.ramp_down_s

    def deceleration_m_per_s2(self, time_since_entry_s: float) -> float:
        """decel(tau) of eq. (16); 0 before entry and after T."""
        tau = time_since_entry_s
        if tau < 0.0 or tau > self.duration_s:
            return 0.0
        a_star = self.plateau_deceleration_m_per_s2
        if tau < self.ramp_up_s:
            decel_0 = self.initial_deceleration_m_per_s2
            slope = self.jerk_m_per_s3 if a_star >= decel_0 else -self.jerk_m_per_s3
            return decel_0 + slope * tau
        plateau_end_s = self.ramp_up_s + self.plateau_s
        if tau < plateau_end_s:
            return a_star
        return max(a_star - self.jerk_m_per_s3 * (tau - plateau_end_s), 0.0)

    def force_N(self, time_since_entry_s: float, mass_kg: float) -> float:
        """Planned control force F_Cp(tau) = -m_R decel(tau), eq. (16)."""
        return -mass_kg * self.deceleration_m_per_s2(time_since_entry_s)


def _profile_kinematics(
    v0: float, decel_0: float, a_star: float, jerk: float, plateau_s: float
) -> tuple[float, float, float, float]:
    """Returns (dt1, dt3, speed removed, distance) of one trapezoid."""
    slope = jerk if a_star >= decel_0 else -jerk
    dt1 = abs(a_star - decel_0) / jerk
    dv1 = decel_0 * dt1 + 0.5 * slope * dt1 * dt1
    x1 = v0 * dt1 - 0.5 * decel_0 * dt1 * dt1 - slope * dt1 * dt1 * dt1 / 6.0
    v1 = v0 - dv1
    x2 = v1 * plateau_s - 0.5 * a_star * plateau_s * plateau_s
    v2 = v1 - a_star * plateau_s
    dt3 = a_star / jerk
    x3 = v2 * dt3 - 0.5 * a_star * dt3 * dt3 + jerk * dt3 * dt3 * dt3 / 6.0
    dv = dv1 + a_star * plateau_s + 0.5 * a_star * a_star / jerk
    return dt1, dt3, dv, x1 + x2 + x3


def _exact_plan(v0, decel_0, speed_to_remove, distance, a_max, jerk) -> BrakingPlan:
    def ramps_only_dv(a_star):
        return _profile_kinematics(v0, decel_0, a_star, jerk, 0.0)[2]

    # The largest a* whose ramps alone remove no more than the target speed
    # (beyond it the plateau would need a negative length).
    lo, hi = 0.0, a_max
    if ramps_only_dv(hi) > speed_to_remove:
        for _ in range(_BISECTION_ITERATIONS):
            mid = 0.5 * (lo + hi)
            if ramps_only_dv(mid) > speed_to_remove:
                hi = mid
            else:
                lo = mid
        a_top = lo
    else:
        a_top = a_max
    a_top = max(a_top, 1e-9)

    def plan_for(a_star):
        dv_ramps = ramps_only_dv(a_star)
        plateau_s = max(speed_to_remove - dv_ramps, 0.0) / a_star
        dt1, dt3, _, covered = _profile_kinematics(v0, decel_0, a_star, jerk, plateau_s)
        return BrakingPlan(decel_0, a_star, dt1, plateau_s, dt3, jerk), covered

    plan, covered = plan_for(a_top)
    if covered >= distance:
        # Not enough room: brake as hard as the limits allow (Stage III will
        # take over at contact).
        return plan
    lo, hi = 0.0, a_top
    for _ in range(_BISECTION_ITERATIONS):
        mid = 0.5 * (lo + hi)
        if mid <= 0.0:
            break
        plan_mid, covered_mid = plan_for(mid)
        if covered_mid > distance:
            lo = mid
        else:
            hi = mid
            plan = plan_mid
    return plan


def _literal_plan(v0, decel_0, energy_to_dissipate, distance, mass, a_max, jerk):
    initial_force_N = -mass * decel_0
    ramp_up_m = ramp_down_m = 0.0
    a_star = a_max
    plateau_s = 0.0
    for _ in range(_LITERAL_ITERATIONS):
        room_m = distance - ramp_up_m - ramp_down_m
        if room_m <= 0.0:
            a_star = a_max
        else:
            # eq. (15), as a magnitude.
            a_star = (energy_to_dissipate - 0.5 * initial_force_N * ramp_down_m) / (mass * room_m)
            a_star = min(max(a_star, 1e-9), a_max)
        dt1, dt3, _, ramp_up_m = _profile_kinematics(v0, decel_0, a_star, jerk, 0.0)
        # Ramp-up distance alone: subtract the ramp-down part of the call above.
        slope = jerk if a_star >= decel_0 else -jerk
        ramp_up_m = v0 * dt1 - 0.5 * decel_0 * dt1 * dt1 - slope * dt1 * dt1 * dt1 / 6.0
        v1 = v0 - (decel_0 * dt1 + 0.5 * slope * dt1 * dt1)
        plateau_room_m = max(distance - ramp_up_m - ramp_down_m, 0.0)
        if v1 <= 0.0:
            plateau_s = 0.0
        elif v1 * v1 >= 2.0 * a_star * plateau_room_m:
            plateau_s = (v1 - math.sqrt(v1 * v1 - 2.0 * a_star * plateau_room_m)) / a_star
        else:
            plateau_s = v1 / a_star
        v2 = v1 - a_star * plateau_s
        ramp_down_m = v2 * dt3 - 0.5 * a_star * dt3 * dt3 + jerk * dt3 * dt3 * dt3 / 6.0
    return BrakingPlan(decel_0, a_star, dt1, plateau_s, dt3, jerk)


def plan_braking(
    velocity_m_per_s: float,
    initial_force_N: float,
    energy_to_dissipate_J: float,
    available_distance_m: float,
    mass_kg: float,
    max_deceleration_m_per_s2: float,
    max_jerk_m_per_s3: float,
    mode: str = "exact",
) -> BrakingPlan | None:
    """Plans the Stage II force profile at entry, eqs. (14)-(16).

    Args:
        velocity_m_per_s: xdot_R(t_0), positive towards the obstacle.
        initial_force_N: F_Cp0, the control force just before entry.
        energy_to_dissipate_J: dE = E_tot - E_SAFE (eq. 14).
        available_distance_m: D = dbar - d_O at entry.
        mass_kg: m_R.
        max_deceleration_m_per_s2: a_m (eq. 8).
        max_jerk_m_per_s3: j_m.
        mode: "exact" (default) or "literal" (eq. 15), see the module doc.

    Returns:
        The plan, or None when there is nothing to brake (dE <= 0, or the
        robot is not moving towards the obstacle) or when no finite plan
        exists (inputs near the float range). A "literal" plan that is not
        finite falls back to the "exact" one.
    """
    require_choice("mode", mode, BRAKING_PLAN_MODES)
    values = (
        velocity_m_per_s,
        initial_force_N,
        energy_to_dissipate_J,
        available_distance_m,
    )
    if not all(math.isfinite(value) for value in values):
        # Unknown state: the caller falls back to the no-plan behaviour
        # (stiffness ramp with critical damping), which is the softer one.
        return None
    if energy_to_dissipate_J <= 0.0 or velocity_m_per_s <= 0.0:
        return None
    decel_0 = min(
        max(-initial_force_N / mass_kg, -max_deceleration_m_per_s2),
        max_deceleration_m_per_s2,
    )
    kinetic_J = 0.5 * mass_kg * velocity_m_per_s * velocity_m_per_s
    end_speed = math.sqrt(max(kinetic_J - energy_to_dissipate_J, 0.0) * 2.0 / mass_kg)
    distance = max(available_distance_m, 0.0)
    plan = None
    if mode == "literal":
        plan = _checked(
            _literal_plan(
                velocity_m_per_s,
                decel_0,
                energy_to_dissipate_J,
                distance,
                mass_kg,
                max_deceleration_m_per_s2,
                max_jerk_m_per_s3,
            )
        )
    if plan is None:
        # Also the fallback of a literal plan that did not converge to a
        # finite profile (e.g. a speed near the float range).
        plan = _checked(
            _exact_plan(
                velocity_m_per_s,
                decel_0,
                velocity_m_per_s - end_speed,
                distance,
                max_deceleration_m_per_s2,
                max_jerk_m_per_s3,
            )
        )
    return plan


def _checked(plan: BrakingPlan) -> BrakingPlan | None:
    """The plan if every field is finite and every duration >= 0, else None.

    None is the controller's no-plan behaviour (stiffness ramp with critical
    damping), so a degenerate plan can never command a NaN force.
    """
    durations = (plan.ramp_up_s, plan.plateau_s, plan.ramp_down_s)
    if all(math.isfinite(value) for value in plan) and min(durations) >= 0.0:
        return plan
    return None
