"""Energy-tank passivity layer, eqs. (22)-(24).

The tank state s stores H(s) = s^2 / 2 (J). Eq. (22) is read as the
port-Hamiltonian tank of [14], s_dot = u xdot_R (the velocity p/m, not the
momentum p, so that the units are energy), and with the transmission ratio
u = -F_C / s of eq. (23) this gives dH/dt = s s_dot = -F_C xdot_R = -P_c
(``docs/interpretation.md``): the tank drains when the controller
injects power into the robot and fills when the controller dissipates.
Eq. (24), F_C = -u s, then passes the stage law's force
through unchanged, except that eq. (23) sets u = 0 (no force) when
H < eps and P_c > 0.

Deviations (both on the safe side, written down here on purpose):

- Discrete accounting. The tank is charged with the *exact* work of the
  zero-order-held force over the last control period, F_C,k-1 (x_k - x_k-1),
  instead of a rectangle rule on P_c: that is the energy the controller really
  exchanged with the robot, so the tank is passive in discrete time.
- Budgeted gating. Literal eq. (23) only gates once H is already below eps,
  so one tick can overshoot below the floor. Here the draw of the held force
  over the next period is bounded by the worst case of the displacement,
  F dx <= |F| (s v T_R + a_m T_R^2) with s = sign(F): a discrete plant steps
  x_k+1 = x_k + T_R v_k+1 (semi-implicit Euler, as Drake's discrete
  MultibodyPlant does), so dx = v T_R + a T_R^2 with |a| <= a_m. That bound
  holds whatever the sign of the velocity now: a force against a slow
  backward motion (P_c = F v < 0 now) still injects energy once it has
  turned the velocity around within the period. Testing only the sign of
  F v (as the literal eq. 23 does) let such a force through and took H below
  eps, and the force then flipped between 0 and ~17 N from tick to tick.
  The force passed is f = |F| b / (b + c |F|) with b = H - eps and
  c = s v T_R + a_m T_R^2: its worst-case draw f c stays below b, so H never
  goes below eps, and f is a continuous function of v and H (no chatter);
  f = |F| when c <= 0 (the force dissipates even in the worst case) and
  f = 0 when b <= 0 and c > 0 (eq. 23's u = 0). With a full tank f differs
  from F by the fraction of the budget one period could use (< 0.1 % on the
  Section V scenario). The tank is also bounded above by H_max (eq. 22 alone
  is unbounded).
- Bounded for any input: :func:`charge_tank_J` keeps H in [0, H_max] whatever
  the work it is charged with (a finite glitch of 1e300 m in the position once
  took H to -1.8e308 J): the work that would take H below 0 or above H_max
  is not booked, an empty tank gates every injecting force to zero, and a
  NaN work (no trustworthy accounting) reads as an empty tank.
- Non-finite inputs fall to the safe side: a NaN or infinite desired force,
  velocity or tank level gives no force (there is no trustworthy budget).
"""

import math
import sys
from typing import NamedTuple

_LARGEST_FINITE_J = sys.float_info.max


def finite_product(a: float, b: float) -> float:
    """a b, saturated at the largest finite float instead of overflowing."""
    product = a * b
    if math.isfinite(product):
        return product
    return math.copysign(_LARGEST_FINITE_J, product) if product == product else 0.0


class TankCommand(NamedTuple):
    """What the tank lets through in one control period.

    Attributes:
        force_N: F_C after eq. (23)-(24) gating.
        predicted_power_W: P_c = F_C xdot_R with the gated force (eq. 6).
        gated: True when the force had to be reduced to respect the floor.
    """

    force_N: float
    predicted_power_W: float
    gated: bool


def tank_energy_J(tank_state: float) -> float:
    """H(s) = s^2 / 2 in J (eq. 23)."""
    return 0.5 * tank_state * tank_state


def tank_state_from_energy(energy_J: float) -> float:
    """Inverse of :func:`tank_energy_J` (s >= 0)."""
    return math.sqrt(2.0 * max(energy_J, 0.0))


def charge_tank_J(
    tank_energy_before_J: float,
    applied_force_N: float,
    displacement_m: float,
    max_tank_energy_J: float,
) -> float:
    """Tank energy after the controller did work ``F * dx`` on the robot.

    Args:
        tank_energy_before_J: H at the previous control tick.
        applied_force_N: the force held during the last period.
        displacement_m: x_R(t_k) - x_R(t_k-1).
        max_tank_energy_J: upper bound H_max.

    Returns:
        H(t_k) = H(t_k-1) - F dx clipped into [0, H_max]; the work done by
        the controller on the robot leaves the tank (eq. 22). For any input
        0 <= H(t_k) <= H_max (for an H_max that is not a finite number >= 0,
        <= the largest finite float): a result below 0 (a huge or -inf work)
        or NaN (a non-finite work, e.g. a NaN position) is read as an empty
        tank, 0 J, so that the gate passes no injecting force until the tank
        has been refilled by dissipation; above H_max (+inf too) it is H_max.
    """
    energy_J = tank_energy_before_J - applied_force_N * displacement_m
    if 0.0 <= energy_J <= max_tank_energy_J <= _LARGEST_FINITE_J:
        return energy_J  # the in-range case: nothing to clip
    return _bounded_tank_energy_J(energy_J, max_tank_energy_J)


def _bounded_tank_energy_J(energy_J: float, max_tank_energy_J: float) -> float:
    """``energy_J`` clipped into [0, H_max]; NaN -> 0 (module doc)."""
    if not 0.0 <= max_tank_energy_J <= _LARGEST_FINITE_J:
        max_tank_energy_J = _LARGEST_FINITE_J  # no usable H_max: the float range
    if energy_J > max_tank_energy_J:
        return max_tank_energy_J
    if energy_J >= 0.0:
        return energy_J
    return 0.0  # below 0 (-inf too) or NaN: an empty tank


def gate_force(
    desired_force_N: float,
    velocity_m_per_s: float,
    tank_energy_now_J: float,
    min_tank_energy_J: float,
    control_period_s: float,
    max_acceleration_m_per_s2: float = 0.0,
) -> TankCommand:
    """Eqs. (23)-(24) with the budgeted gating described in the module doc.

    Args:
        desired_force_N: the stage law's F_C.
        velocity_m_per_s: xdot_R.
        tank_energy_now_J: H(s) now.
        min_tank_energy_J: eps > 0.
        control_period_s: T_R > 0 (the prediction horizon of the draw).
        max_acceleration_m_per_s2: a_m >= 0, the largest |acceleration| of the
            robot over the period (eq. 8); it bounds how far the robot can
            move along the force beyond v T_R.

    Returns:
        The force passed through (eq. 24) or reduced (eq. 23); the worst-case
        draw over the next period is below H - eps, and the force is finite
        and never larger in magnitude than the desired one.
    """
    if not (
        math.isfinite(desired_force_N)
        and math.isfinite(velocity_m_per_s)
        and math.isfinite(tank_energy_now_J)
    ):
        return TankCommand(0.0, 0.0, desired_force_N != 0.0)
    if desired_force_N == 0.0:
        return TankCommand(0.0, 0.0, False)
    magnitude_N = abs(desired_force_N)
    direction = 1.0 if desired_force_N > 0.0 else -1.0
    # Worst-case displacement along the force over one period (module doc).
    reach_m = direction * velocity_m_per_s * control_period_s + (
        max_acceleration_m_per_s2 * control_period_s * control_period_s
    )
    if reach_m <= 0.0:
        # Dissipates even in the worst case: eq. (24) passes it through.
        return TankCommand(
            desired_force_N, finite_product(desired_force_N, velocity_m_per_s), False
        )
    budget_J = tank_energy_now_J - min_tank_energy_J
    if budget_J <= 0.0:
        return TankCommand(0.0, 0.0, True)
    # f c < b, continuous in v and H; written as a ratio of terms that
    # cannot overflow together (b / (b + c |F|) lies in (0, 1]).
    scale = budget_J / (budget_J + reach_m * magnitude_N)
    if not scale < 1.0:
        return TankCommand(
            desired_force_N, finite_product(desired_force_N, velocity_m_per_s), False
        )
    force_N = desired_force_N * scale
    return TankCommand(force_N, finite_product(force_N, velocity_m_per_s), True)
