"""Gains a sampled controller can apply to a given inertia: the rules of docs/robots.md.

A controller that runs every T_R seconds and holds its torque between ticks
(as ours does, at the plant's step) is a discrete-time law. A damper b on an
inertia m removes ``b T_R / m`` of the velocity it sees in one tick. At 1 it
removes all of it; above 1 it reverses the velocity every tick, and above 2
the motion grows (the explicit Euler limit). A spring k on m rings at
omega_n = sqrt(k / m); once ``omega_n T_R`` nears 2 the sampled spring is
unstable too. Which inertia matters is the smallest one the term acts on:
a 10 g fingertip, or a wrist about its own axis (under 1 g m^2 on a six-joint
arm's bare flange).

So the arm's task-space gains, when a scenario does not set them, are the
nominal values capped by the model's inertia at the start posture:

    b <= DAMPING_TICK_RATIO m_min / T_R
    k <= (STIFFNESS_TICK_RATIO / T_R)^2 m_min

with m_min the smallest effective inertia of the term (below). The nominal
values are arm.yaml's, sized for the paper's 1000 N/m, 100 N s/m impedance;
on the shipped Panda no cap is active, so it runs exactly as before the
rules. Pure numpy: the Drake side (the mass matrix and Jacobians at q(0)) is
``msea_drake.scenes.arm.model_gains``.

An extension of the paper, whose slider has one known mass; docs/robots.md,
"Gains from the model", gives the numbers of every shipped arm.
"""

import dataclasses
import math

import numpy as np

from msea_drake.core.validation import require_non_negative, require_positive

__all__ = [
    "DAMPING_TICK_RATIO",
    "STIFFNESS_TICK_RATIO",
    "CappedGain",
    "EffectiveInertias",
    "cap_gain",
    "effective_inertias",
    "max_damping",
    "max_stiffness",
]

#: b T_R / m_min at most: below 1, where the sampled damper starts to reverse
#: the velocity it damps within a tick, with 20 % left for the coupling to
#: the other terms (the shipped files that set B_r by hand sit at 0.39-0.47
#: of it; at 4.4 a six-joint arm spun its wrist and folded; docs/robots.md).
DAMPING_TICK_RATIO = 0.8

#: omega_n T_R at most: at 1 the sampled spring resolves its own period with
#: 2 pi ticks, half the explicit limit of 2.
STIFFNESS_TICK_RATIO = 1.0


def _require_inertia(inertia: float) -> float:
    """``inertia`` if > 0 (inf allowed: a term that acts on nothing), else ValueError."""
    inertia = float(inertia)
    if not inertia > 0.0:
        raise ValueError(f"inertia = {inertia!r} is out of range: it must be > 0 (inf allowed)")
    return inertia


def max_damping(inertia: float, control_period_s: float) -> float:
    """The largest damping a sampled law may apply to ``inertia`` (module doc).

    Args:
        inertia: m_min (kg, or kg m^2 for a rotation, or kg m^2 for a
            joint), > 0; ``math.inf`` when the term acts on nothing.
        control_period_s: T_R (s), > 0.

    Returns:
        DAMPING_TICK_RATIO m_min / T_R (N s/m, N m s/rad), inf for an
        infinite inertia.
    """
    _require_inertia(inertia)
    require_positive("control_period_s", control_period_s)
    return DAMPING_TICK_RATIO * inertia / control_period_s


def max_stiffness(inertia: float, control_period_s: float) -> float:
    """The largest stiffness a sampled law may apply to ``inertia`` (module doc).

    Args:
        inertia: m_min (kg, kg m^2), > 0, or ``math.inf``.
        control_period_s: T_R (s), > 0.

    Returns:
        (STIFFNESS_TICK_RATIO / T_R)^2 m_min (N/m, N m/rad).
    """
    _require_inertia(inertia)
    require_positive("control_period_s", control_period_s)
    return (STIFFNESS_TICK_RATIO / control_period_s) ** 2 * inertia


@dataclasses.dataclass(frozen=True)
class EffectiveInertias:
    """The smallest inertia each task-space term acts on, at one posture.

    Attributes:
        translational_kg: 1 / lambda_max(J_v M^-1 J_v^T): the lightest
            direction of the TCP's translation.
        rotational_kg_m2: 1 / lambda_max(J_w M^-1 J_w^T): the lightest
            axis of the TCP's rotation (a wrist about its own axis).
        posture_kg_m2: 1 / lambda_max(M^-1 N^T) with N the dynamically
            consistent null-space projector of the 6-row task Jacobian:
            the lightest null-space motion; inf when there is none (six
            joints or fewer).
    """

    translational_kg: float
    rotational_kg_m2: float
    posture_kg_m2: float


def _smallest_inertia(mobility: np.ndarray) -> float:
    """1 / the largest eigenvalue of a symmetric mobility matrix (inf for none)."""
    largest = float(np.linalg.eigvalsh(0.5 * (mobility + mobility.T)).max(initial=0.0))
    # Below this the mobility is round-off of an empty null space.
    return 1.0 / largest if largest > 1e-9 else math.inf


def effective_inertias(mass_matrix: np.ndarray, task_jacobian: np.ndarray) -> EffectiveInertias:
    """The inertias of :class:`EffectiveInertias` from M(q) and the task Jacobian.

    Args:
        mass_matrix: M(q) (n x n), symmetric positive definite.
        task_jacobian: J (6 x n): the TCP's [omega; v] rows, in that order
            (Drake's spatial velocity Jacobian).

    Returns:
        The smallest translational, rotational and null-space inertias.

    Raises:
        ValueError: for mismatched shapes or a mass matrix that is not
            positive definite.
    """
    mass_matrix = np.asarray(mass_matrix, dtype=float)
    task_jacobian = np.asarray(task_jacobian, dtype=float)
    n = mass_matrix.shape[0]
    if mass_matrix.shape != (n, n) or task_jacobian.shape != (6, n):
        raise ValueError(
            f"mass_matrix {mass_matrix.shape} and task_jacobian {task_jacobian.shape} must "
            f"be (n, n) and (6, n)"
        )
    try:
        mobility = np.linalg.inv(np.linalg.cholesky(mass_matrix))
    except np.linalg.LinAlgError as error:
        raise ValueError("mass_matrix must be symmetric positive definite") from error
    inverse_mass = mobility.T @ mobility
    rotational = task_jacobian[:3] @ inverse_mass @ task_jacobian[:3].T
    translational = task_jacobian[3:] @ inverse_mass @ task_jacobian[3:].T
    # M^-1 N^T = M^-1 - M^-1 J^T Lambda J M^-1, Lambda = (J M^-1 J^T)^+: the
    # velocity a null-space torque can make (symmetric, positive semidefinite).
    task_mobility = task_jacobian @ inverse_mass @ task_jacobian.T
    inertia = np.linalg.pinv(task_mobility, rcond=1e-10, hermitian=True)
    projected = inverse_mass @ task_jacobian.T
    null_mobility = inverse_mass - projected @ inertia @ projected.T
    return EffectiveInertias(
        translational_kg=_smallest_inertia(translational),
        rotational_kg_m2=_smallest_inertia(rotational),
        posture_kg_m2=_smallest_inertia(null_mobility),
    )


@dataclasses.dataclass(frozen=True)
class CappedGain:
    """One gain: the nominal value, the model's cap and what was applied.

    Attributes:
        value: min(nominal, cap), what the controller applies.
        nominal: the value before the cap (arm.yaml's).
        cap: the cap (:func:`max_damping` or :func:`max_stiffness`), inf
            where the term acts on nothing.
        inertia: the inertia the cap was computed for.
    """

    value: float
    nominal: float
    cap: float
    inertia: float

    @property
    def capped(self) -> bool:
        """True when the model's cap, not the nominal value, sets the gain."""
        return self.value < self.nominal


def cap_gain(nominal: float, inertia: float, control_period_s: float, kind: str) -> CappedGain:
    """The nominal gain capped for ``inertia`` (module doc).

    Args:
        nominal: the gain without the cap, >= 0 (N/m, N s/m, ...).
        inertia: the smallest inertia the term acts on, > 0 or inf.
        control_period_s: T_R (s), > 0.
        kind: "damping" or "stiffness".

    Returns:
        The capped gain.
    """
    require_non_negative("nominal", nominal)
    if kind == "damping":
        cap = max_damping(inertia, control_period_s)
    elif kind == "stiffness":
        cap = max_stiffness(inertia, control_period_s)
    else:
        raise ValueError(f"kind = {kind!r} is not allowed: use 'damping' or 'stiffness'")
    return CappedGain(value=min(nominal, cap), nominal=nominal, cap=cap, inertia=inertia)
