"""The arm job's push books: the energy books along u of a run with a person who pushes.

:func:`push_books` (docs/arm.md, "A person who pushes"): the person's work,
the control's work, the books' residual, the robot-attributable energy in
Stage III and the rebound speed. Moved from ``msea_drake.scenes.arm.job``,
which re-exports it.
"""

import numpy as np

from msea_drake.core import push
from msea_drake.scenes.arm.contact_analysis import CONTACT_FORCE_THRESHOLD_N
from msea_drake.scenes.arm.run_log import ArmRunLog

#: A push's rebound is looked for this long after it ends (s).
REBOUND_WINDOW_S = 0.5


def push_books(log: ArmRunLog, stage3) -> dict:
    """The energy books along u of a run with a person who pushes (docs/arm.md).

    Along the critical axis u of each tick (the axis the law acts on):

    - the person's work, dW_H,k = F_H,k-1 (s_k - s_k-1), with F_H = -u . (the
      sum of the contact forces on the human), the contact force on the
      robot along u, and s the axis position (``core.push.held_work_steps_J``);
    - the control's work, dW_C,k = F_C,k-1 (s_k - s_k-1);
    - the books along u: dK = dW_C + dW_H per tick, K = m_u v_u^2 / 2; their
      largest imbalance within a Stage III stay is ``energy_books_residual_J``;
    - the robot-attributable energy: eq. (5)'s E minus the person's share
      K_P of the kinetic energy (``core.push.push_energy_books``), its
      largest value over the Stage III ticks.

    Args:
        log: the run.
        stage3: per tick, True in Stage III (MSEA's applied stage; for IC and
            SEA, which have none, the FSM's).

    Returns:
        The JSON-ready fields, and per-contact person's work (key
        ``"contact_person_work_J"``, one value per contact).
    """
    count = log.time_s.size
    critical = np.clip(np.rint(log.task["critical_obstacle"]).astype(int), 0, None)
    ticks = np.arange(count)
    rows = log.contact_axes[critical, :, ticks]
    mass, position, velocity = rows[:, 0], rows[:, 2], rows[:, 3]
    same_axis = np.concatenate(([True], critical[1:] == critical[:-1]))
    axis = np.array([log.task[f"axis_{name}"] for name in "xyz"])
    force_on_robot_N = -(axis * log.human_forces_N.sum(axis=0)).sum(axis=0)
    person = push.held_work_steps_J(force_on_robot_N, position, same_axis)
    control = push.held_work_steps_J(log.telemetry["force_N"], position, same_axis)
    kinetic = push.kinetic_energy_steps_J(mass, velocity, same_axis)
    contact = log.contact_force_N > CONTACT_FORCE_THRESHOLD_N
    books = push.push_energy_books(
        log.telemetry["total_energy_J"], 0.5 * mass * velocity**2, person, control
    )
    contact_work = [float(person[a:b].sum()) for a, b in push.stays(contact)]
    injected = [max(float(np.cumsum(person[a:b]).max()), 0.0) for a, b in push.stays(contact)]
    period_s = float(log.time_s[1] - log.time_s[0])
    ends = push.push_ends(person, contact)
    return {
        "person_work_J": float(sum(contact_work)),
        "person_injected_work_J": float(sum(injected)),
        "robot_energy_stage3_J": float(books.robot_energy_J[stage3].max())
        if np.any(stage3)
        else None,
        "energy_books_residual_J": push.books_residual_J(kinetic, control, person, stage3),
        "rebound_speed_m_per_s": push.rebound_speed_m_per_s(
            log.task["approach_speed_m_per_s"], ends, round(REBOUND_WINDOW_S / period_s)
        ),
        "contact_person_work_J": contact_work,
    }
