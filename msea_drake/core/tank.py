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
  so one tick can overshoot below the floor. Here a force whose predicted draw
  over the next period, F (v T_R + a_m T_R^2 / 2), would take H below eps is
  scaled down to use at most the remaining budget H - eps; when H <= eps this is eq. (23)'s
  u = 0. The tank is also bounded above by H_max (eq. 22 alone is unbounded).
"""

import math
from typing import NamedTuple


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
        H(t_k) = min(H_max, H(t_k-1) - F dx); the work done by the controller
        on the robot leaves the tank (eq. 22).
    """
    return min(tank_energy_before_J - applied_force_N * displacement_m, max_tank_energy_J)


def gate_force(
    desired_force_N: float,
    velocity_m_per_s: float,
    tank_energy_now_J: float,
    min_tank_energy_J: float,
    control_period_s: float,
    max_acceleration_m_per_s2: float = 0.0,
) -> TankCommand:
    """Eqs. (23)-(24) with the budgeted gating described in the module doc.

    The draw over the next period is predicted as F (v T_R + a_max T_R^2 / 2):
    the held force does work over the displacement, which the robot's own
    acceleration (at most a_m = F_m / m_R) lengthens beyond v T_R.

    Args:
        desired_force_N: the stage law's F_C.
        velocity_m_per_s: xdot_R.
        tank_energy_now_J: H(s) now.
        min_tank_energy_J: eps > 0.
        control_period_s: T_R > 0 (the prediction horizon of the draw).
        max_acceleration_m_per_s2: a_m >= 0 for the second-order term.

    Returns:
        The force passed through (eq. 24) or reduced (eq. 23).
    """
    power_W = desired_force_N * velocity_m_per_s
    if power_W <= 0.0:
        return TankCommand(desired_force_N, power_W, False)
    budget_J = tank_energy_now_J - min_tank_energy_J
    draw_J = power_W * control_period_s + abs(desired_force_N) * (
        0.5 * max_acceleration_m_per_s2 * control_period_s * control_period_s
    )
    if draw_J <= budget_J:
        return TankCommand(desired_force_N, power_W, False)
    if budget_J <= 0.0:
        return TankCommand(0.0, 0.0, True)
    scale = budget_J / draw_J
    return TankCommand(desired_force_N * scale, power_W * scale, True)
