"""A person who pushes: Stage III's yield law and the energy books along u.

An extension of the paper (docs/interpretation.md, "A person who pushes"),
after its own future work, "routing system energy instead of its
dissipation". Stage III as printed (eqs. 19-21) treats every elongation of the
virtual spring alike: when the person drives the robot back, the spring is
stretched by the person's push, and the damping 2 sqrt(m_u k) b v pushes back
into the person in proportion to the speed they push at. Both are energy the
*person* brought, held or returned by the robot's control. With
``MseaParams.push_response = "yield"`` Stage III yields instead:

- **Ratchet.** The retreat the person causes does not stretch the spring: while
  the spring presses toward the person (elongation e' = x_V - delta - x > 0),
  each tick's retreat -dx > 0 moves the spring's anchor back with the robot,
  delta += min(-dx, e'). The anchor never moves toward the person within a
  Stage III stay, and never behind the robot (delta <= max(x_V - x, 0)), so
  nothing the person pushed in is stored to spring back at them: no rebound.
- **Bounded push.** The force toward the person is at most
  F_Y = sqrt(2 k_0 E_SAFE), the largest spring force eq. (20) allows; the
  damping opposing a motion away from the person is the contact stiffness's
  critical damping 2 sqrt(m_u k_0) (eq. 13 at k_0), not that of the capped k,
  which is 0 once the person's push has carried the kinetic energy above
  E_SAFE (eq. 20), so the robot still sheds the push's energy once the push
  ends, with a force that never exceeds F_Y.
- **Routing.** Eq. (21)'s power limit P_SAFE applies to motion toward the
  person only: energy the control spends on moving away (a spring that pulls
  back from the person) is bounded by eq. (20) and the tank, not by P_SAFE.

The books (:func:`push_energy_books`) split the energy along u, eq. (5), into
the person's share and the robot's: the person's work W_H along u enters the
person's account P, which is clamped to [0, E]; what remains, E - P, is the
*robot-attributable* energy. Eq. (20) keeps it at most E_SAFE whatever the
person does (tests/test_push.py), because with the kinetic energy below E_SAFE
the whole E is, and above it k = 0 and the control only dissipates.
"""

import math
from typing import NamedTuple

import numpy as np


def yield_force_limit_N(contact_stiffness_N_per_m: float, safe_energy_J: float) -> float:
    """F_Y = sqrt(2 k_0 E_SAFE) (N), the largest force eq. (20)'s spring can press with.

    Args:
        contact_stiffness_N_per_m: k_0 > 0.
        safe_energy_J: E_SAFE > 0.
    """
    return math.sqrt(2.0 * contact_stiffness_N_per_m * safe_energy_J)


def ratchet_offset_m(offset_m: float, error_m: float, displacement_m: float) -> float:
    """The anchor's offset delta after one tick of the yield law (module doc).

    Args:
        offset_m: delta >= 0 (m) before this tick: the anchor of the Stage III
            spring sits at x_V - delta along u.
        error_m: e = x_V - x (m) now, positive toward the person.
        displacement_m: dx = x_k - x_k-1 (m) along u over the last period
            (negative: the robot moved away from the person).

    Returns:
        delta (m) in [0, max(e, 0)]: the last retreat taken up while the
        spring pressed toward the person, and never an anchor behind the
        robot. A non-finite input keeps delta (clipped to the same range);
        a non-finite error gives 0.
    """
    if not math.isfinite(error_m):
        return 0.0
    offset = offset_m if math.isfinite(offset_m) else 0.0
    pressing_m = error_m - offset  # e' after the retreat, before it is taken up
    if displacement_m < 0.0 and pressing_m > 0.0:
        offset += min(-displacement_m, pressing_m)
    return min(max(offset, 0.0), max(error_m, 0.0))


class PushBooks(NamedTuple):
    """The energy books along u over a run (one value per tick).

    Attributes:
        person_work_J: W_H, the person's cumulative work along u on the robot
            (J).
        person_energy_J: K_P, the person's share of the robot's kinetic
            energy along u (J), in [0, K].
        robot_energy_J: E - K_P (J), the robot-attributable energy.
    """

    person_work_J: np.ndarray
    person_energy_J: np.ndarray
    robot_energy_J: np.ndarray


def push_energy_books(
    energy_J, kinetic_energy_J, person_work_step_J, control_work_step_J
) -> PushBooks:
    """The person's and the robot's shares of the energy along u (module doc).

    E = K + S (eq. 5): the kinetic energy K = m_u v^2 / 2 and the virtual
    spring's S = k e'^2 / 2. The spring is the control's own storage, so S
    is always the robot's. Of K, the person's share evolves as

        K_P,k = clamp(K_P,k-1 + dW_H,k + min(dW_C,k, 0), 0, K_k)

    the person's work enters it (and their negative work, the robot pushing
    on them, leaves it first), the control's braking work comes out of it
    first, and it is never more than K. The robot-attributable energy is
    E - K_P. Every choice between the two shares gives the energy to the
    robot, so the claim E - K_P <= E_SAFE is the hardest reading.

    Args:
        energy_J: E_k (J), eq. (5) along u, per tick.
        kinetic_energy_J: K_k (J) along u, per tick.
        person_work_step_J: dW_H,k (J), the person's work along u over the
            period that ends at tick k.
        control_work_step_J: dW_C,k (J), the control force's work likewise.

    Returns:
        The books; a non-finite step counts as no work.
    """
    energy = np.asarray(energy_J, dtype=float)
    kinetic = np.asarray(kinetic_energy_J, dtype=float)

    def finite(values):
        return np.nan_to_num(np.asarray(values, dtype=float), nan=0.0, posinf=0.0, neginf=0.0)

    person_steps = finite(person_work_step_J)
    inflow = person_steps + np.minimum(finite(control_work_step_J), 0.0)
    person = np.zeros_like(energy)
    level = 0.0
    for index in range(energy.size):
        level = min(max(level + inflow[index], 0.0), max(kinetic[index], 0.0))
        person[index] = level
    return PushBooks(np.cumsum(person_steps), person, energy - person)


def held_work_steps_J(force_N, position_m, same_axis=None) -> np.ndarray:
    """The work of a zero-order-held force along u, tick by tick (J).

    W_k = F_k-1 (s_k - s_k-1): the force held over the period that ends at
    tick k times the displacement along u over it (the tank's exact work,
    eq. 22, for the control force; the same for the person's).

    Args:
        force_N: F_k along u (N), per tick.
        position_m: s_k along u (m), per tick.
        same_axis: per tick, False where the axis changed since the last
            tick (no work: two axes' coordinates are not comparable);
            None: never.

    Returns:
        W (J), W_0 = 0; a non-finite product counts as 0.
    """
    force = np.asarray(force_N, dtype=float)
    position = np.asarray(position_m, dtype=float)
    work = np.zeros_like(position)
    work[1:] = force[:-1] * np.diff(position)
    if same_axis is not None:
        work[~np.asarray(same_axis, dtype=bool)] = 0.0
    return np.nan_to_num(work, nan=0.0, posinf=0.0, neginf=0.0)


def kinetic_energy_steps_J(mass_kg, velocity_m_per_s, same_axis=None) -> np.ndarray:
    """The change of the kinetic energy along u that forces can explain (J).

    dK_k = m_bar (v_k^2 - v_k-1^2) / 2 with m_bar the mean of m_u over the
    period: the work of the forces along u, m_u a_u v_u, integrated; the part
    1/2 v^2 dm_u (the arm's m_u changes with its posture) is no force's
    work and is left out.

    Args:
        mass_kg: m_u (kg), per tick.
        velocity_m_per_s: v_u (m/s), per tick.
        same_axis: as in :func:`held_work_steps_J`.

    Returns:
        dK (J), dK_0 = 0.
    """
    mass = np.asarray(mass_kg, dtype=float)
    velocity = np.asarray(velocity_m_per_s, dtype=float)
    change = np.zeros_like(velocity)
    change[1:] = 0.25 * (mass[1:] + mass[:-1]) * (velocity[1:] ** 2 - velocity[:-1] ** 2)
    if same_axis is not None:
        change[~np.asarray(same_axis, dtype=bool)] = 0.0
    return np.nan_to_num(change, nan=0.0, posinf=0.0, neginf=0.0)


def stays(active) -> list[tuple[int, int]]:
    """(first, one past the last) tick of each run of True in ``active``."""
    flags = np.concatenate(([0], np.asarray(active, dtype=int), [0]))
    edges = np.flatnonzero(np.diff(flags))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def books_residual_J(kinetic_steps_J, control_steps_J, person_steps_J, active) -> float:
    """The largest imbalance of the kinetic books within one stay (J).

    Within each run of active ticks, the residual R = sum (dK - W_C - W_H)
    from the stay's first tick on; returns max |R| over every tick of every
    stay (0 without one). Exact for a point mass under the two forces and a
    held force; on the arm it also collects the coupling of the other
    directions and the turning of u (docs/arm.md, "A person who pushes").
    """
    residual = (
        np.asarray(kinetic_steps_J, dtype=float)
        - np.asarray(control_steps_J, dtype=float)
        - np.asarray(person_steps_J, dtype=float)
    )
    largest = 0.0
    for first, end in stays(active):
        # The first tick's step belongs to the period before the stay.
        running = np.cumsum(residual[first + 1 : end])
        if running.size:
            largest = max(largest, float(np.abs(running).max()))
    return largest


def push_ends(person_steps_J, contact, min_work_J: float = 1e-3) -> list[int]:
    """The tick each push ends: per contact, where the person's work peaks.

    A contact is a push when the person's net work along u on the robot
    over it reaches ``min_work_J``; it ends at the tick where the person's
    cumulative work over the contact is largest (after it the person does
    no net work on the robot: they hold or retreat).

    Args:
        person_steps_J: dW_H,k (J) per tick.
        contact: per tick, True in contact.
        min_work_J: the least net work (J) that makes a push.

    Returns:
        One tick index per push.
    """
    steps = np.asarray(person_steps_J, dtype=float)
    ends = []
    for first, end in stays(contact):
        running = np.cumsum(steps[first:end])
        if running.size and running.max() >= min_work_J:
            ends.append(first + int(np.argmax(running)))
    return ends


def rebound_speed_m_per_s(approach_speed_m_per_s, ends, window_ticks: int) -> float | None:
    """The robot's largest speed toward the person after a push ends (m/s).

    Args:
        approach_speed_m_per_s: v_u (m/s) per tick, positive toward the
            person (along the critical axis).
        ends: the ticks the pushes end (:func:`push_ends`).
        window_ticks: how many ticks after each end to look at.

    Returns:
        max(0, max v_u) over the windows; None without a push.
    """
    if not ends:
        return None
    speed = np.asarray(approach_speed_m_per_s, dtype=float)
    largest = 0.0
    for end in ends:
        window = speed[end : end + window_ticks]
        if window.size:
            largest = max(largest, float(np.nanmax(window)))
    return largest
