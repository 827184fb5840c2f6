"""The contact axis of a many-DOF robot: projections onto u and the task torque.

The paper's laws (eqs. (4)-(24)) act along one direction. On an arm that
direction is the unit vector u from the robot's closest point C to the
critical obstacle. Every tick, :meth:`ContactAxisProjector.project` turns the
robot's model at the current state into the scalar quantities the laws need
along u, and the task torque functions below turn the law's result back into
joint torques:

- J_u = u^T J_C (1 x n), with J_C the translational Jacobian of the point C
  (3 x n, world frame);
- the effective mass along u, m_u = 1 / (J_u M^-1 J_u^T) (kg): the mass a
  force along u at C "feels" (Khatib's operational-space inertia, one row);
- the force limit along u, F_m,u = min_i tau_max,i / |J_u,i| (N): the largest
  force along u at C that the joint torques J_u^T F can hold without any
  joint exceeding its limit; a_m = F_m,u / m_u is then the braking
  acceleration of eq. (8) along u;
- the approach speed v_u = J_u v (m/s, positive while C moves toward the
  obstacle);
- the dynamically consistent null-space projection of a posture torque tau_0:
  N^T tau_0 = tau_0 - J_E^T Lambda_E J_E M^-1 tau_0 with
  Lambda_E = (J_E M^-1 J_E^T)^-1 and J_E the task (TCP) Jacobian, so the
  posture term causes no task-space acceleration.

The task force at the TCP keeps the nominal impedance (k_p, b_p) orthogonal to
u and applies the axis law along u:
F = k_p e + (k_u - k_p) u (u . e) - b_p xdot - (b_u - b_p) u (u . xdot)
(:func:`axis_impedance_force_N`), or, when the law yields a force rather
than gains, F = (I - u u^T)(k_p e - b_p xdot) + u F_u
(:func:`axis_force_with_orthogonal_impedance_N`); tau = J_E^T F + N^T tau_0
(:func:`task_joint_torque_N_m`). For the slider everything is the identity:
n = 1, J = [1], so m_u = m_R, F_m,u = F_m and v_u = xdot_R.

Speed: ``ContactAxisProjector.project`` (one axis) uses one Cholesky
factorization of M and one triangular-system solve with all right-hand
sides stacked (J_E^T, J_u^T, tau_0); every quantity is then an entry of the
Gram matrix Y^T Y with Y = L^-1 [J_E^T, J_u^T, tau_0], and no n x n
projector is formed. :func:`project_axes` (N axes, the arm's per-tick path)
forms M^-1 once with the projector's ``inverse`` instead.

No Drake import: this module is plain Python and numpy, so it runs in a real
control loop without pydrake. The two dense linear-algebra calls of the
per-tick path, the positive-definiteness test of M and the inverse, are
arguments of :class:`ContactAxisProjector` (``positive_definite_test``,
``inverse``) with numpy defaults (:func:`numpy_is_positive_definite`,
``numpy.linalg.inv``). Inside a Drake simulation the caller passes Drake's
Eigen-backed ``pydrake.math.IsPositiveDefinite`` and ``inv``
(``msea_drake.systems.arm_task_controller`` does): measured in the arm
simulation they take 6-10 us against 24-37 us for numpy's, whose wrappers
and LAPACK path the plant's step evicts from the caches.

Guards (runtime faults never raise and never return NaN; see
:class:`AxisProjection`):

- J_u ~ 0 (C on the welded base, or u = 0): C cannot move along u, its
  effective mass is unbounded. m_u is capped at ``max_effective_mass_kg``
  (continuously: m_u = 1 / max(J_u M^-1 J_u^T, 1 / m_cap)), which is the
  conservative side for the laws (a larger kinetic energy along u, a smaller
  braking acceleration F_m,u / m_u). In F_m,u each |J_u,i| is floored at
  ``min_axis_jacobian_norm_m``, so it stays finite; v_u = J_u v is then ~0.
- M not positive definite, not finite, or ill-conditioned (the smallest
  eigenvalue of its symmetric part below trace(M) / ``max_mass_matrix_condition``,
  which bounds cond(M) <= ``max_mass_matrix_condition``;
  :func:`mass_matrix_is_usable`): m_u = m_cap, the null-space torque is 0
  (the posture term is dropped rather than applied without dynamic
  consistency), F_m,u and v_u (which do not need M) are kept.
- A singular task Jacobian (the arm at a kinematic singularity): J_E M^-1
  J_E^T is regularized by ``task_regularization`` times its mean diagonal.
  The null-space torque stays bounded: |N^T tau_0| <= (1 + sqrt(cond M))
  |tau_0|, because Lambda_E's ridge solution never amplifies L^-1 tau_0.
- Non-finite J_C, v or u: v_u = 0, m_u = m_cap, F_m,u floored as above (or
  the smallest torque limit over ``min_axis_jacobian_norm_m`` if that is not
  finite either) and a zero null-space torque, flagged so the caller can
  treat the tick as a sensing fault.
"""

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from msea_drake.core.validation import require_finite, require_positive

#: :attr:`AxisProjection.status` bits (0 = every quantity is exact).
STATUS_OK = 0
#: |J_u| < ``min_axis_jacobian_norm_m`` or m_u was capped: C barely moves along u.
STATUS_AXIS_DEGENERATE = 1
#: M was not usable (see the module docstring); m_u = m_cap, no posture term.
STATUS_MASS_MATRIX_INVALID = 2
#: An input was not finite; v_u = 0, m_u = m_cap, no posture term.
STATUS_NON_FINITE_INPUT = 4


def numpy_is_positive_definite(matrix: np.ndarray, tolerance: float) -> bool:
    """Drake's ``IsPositiveDefinite(matrix, tolerance)`` in numpy (the default test).

    True if ``matrix`` is symmetric and its smallest eigenvalue exceeds
    tolerance max(1, max_i |lambda_i|), the test of
    ``drake::math::IsPositiveDefinite`` (``math/matrix_util.h``), so either
    can be a :class:`ContactAxisProjector`'s ``positive_definite_test``.

    Args:
        matrix: A square matrix.
        tolerance: >= 0 (dimensionless).

    Returns:
        Whether the matrix is positive definite to the tolerance; False (no
        exception) for non-finite entries.
    """
    if not np.isfinite(matrix).all() or not np.array_equal(matrix, matrix.T):
        return False
    eigenvalues = np.linalg.eigvalsh(matrix)  # ascending
    return bool(eigenvalues[0] > tolerance * max(1.0, float(np.abs(eigenvalues).max())))


class AxisProjection(NamedTuple):
    """The robot's quantities along the contact axis u at one instant.

    Attributes:
        effective_mass_kg: m_u = 1 / (J_u M^-1 J_u^T) (kg), capped at the
            projector's ``max_effective_mass_kg``.
        max_force_N: F_m,u = min_i tau_max,i / |J_u,i| (N).
        velocity_m_per_s: v_u = J_u v (m/s), positive while the point C
            moves along u (toward the obstacle).
        axis_jacobian: J_u = u^T J_C (n,) (m/rad for revolute joints).
        null_space_torque_N_m: N^T tau_0 (n,) (N m), the posture torque
            projected into the task's dynamically consistent null space.
        status: Bitwise OR of the ``STATUS_*`` flags; 0 when all is exact.
    """

    effective_mass_kg: float
    max_force_N: float
    velocity_m_per_s: float
    axis_jacobian: np.ndarray
    null_space_torque_N_m: np.ndarray
    status: int


class ContactAxisProjector:
    """Projects a robot's dynamics onto a contact axis u (see module docstring)."""

    def __init__(
        self,
        torque_limits_N_m,
        *,
        max_effective_mass_kg: float = 1e3,
        min_axis_jacobian_norm_m: float = 1e-6,
        max_mass_matrix_condition: float = 1e8,
        task_regularization: float = 1e-12,
        positive_definite_test: Callable[[np.ndarray, float], bool] = numpy_is_positive_definite,
        inverse: Callable[[np.ndarray], np.ndarray] = np.linalg.inv,
    ) -> None:
        """Validates and stores the limits.

        Args:
            torque_limits_N_m: tau_max (n,), each > 0 (N m for revolute,
                N for prismatic joints); n >= 1.
            max_effective_mass_kg: m_cap (kg), > 0: the value of m_u when the
                point cannot move along u (J_u ~ 0) or M is unusable.
            min_axis_jacobian_norm_m: Threshold (m/rad), > 0, below which
                |J_u| counts as zero, and the floor of each |J_u,i| in F_m,u.
            max_mass_matrix_condition: Bound on cond(M), > 1: M is used
                only if its smallest eigenvalue is at least trace(M) / this
                (:func:`mass_matrix_is_usable`).
            task_regularization: Ridge factor (dimensionless), > 0, times the
                mean diagonal of J_E M^-1 J_E^T, added to its diagonal.
            positive_definite_test: ``(matrix, tolerance) -> bool`` with the
                semantics of Drake's ``IsPositiveDefinite``; it may raise
                ``RuntimeError`` or ``numpy.linalg.LinAlgError`` on
                non-finite entries (read as "not usable"). Inside a Drake
                simulation pass ``pydrake.math.IsPositiveDefinite`` (faster
                there, see the module docstring).
            inverse: ``matrix -> matrix^-1`` for the n x n M and the m x m
                task Gram matrix of :func:`project_axes`; pass
                ``pydrake.math.inv`` inside a Drake simulation.

        Raises:
            ValueError: If a parameter is out of range.
        """
        limits = np.asarray(torque_limits_N_m, dtype=float)
        if limits.ndim != 1 or limits.size < 1:
            raise ValueError(
                f"torque_limits_N_m = {torque_limits_N_m!r} is not allowed: "
                "it must be a non-empty 1-D sequence"
            )
        for index, value in enumerate(limits):
            require_positive(f"torque_limits_N_m[{index}]", value)
        self._torque_limits = limits.copy()
        self._torque_limits.setflags(write=False)
        self._max_mass_kg = require_positive("max_effective_mass_kg", max_effective_mass_kg)
        self._min_jacobian = require_positive("min_axis_jacobian_norm_m", min_axis_jacobian_norm_m)
        condition = require_finite("max_mass_matrix_condition", max_mass_matrix_condition)
        if condition <= 1.0:
            raise ValueError(
                f"max_mass_matrix_condition = {condition!r} is out of range: it must be > 1"
            )
        self._max_condition = condition
        self._regularization = require_positive("task_regularization", task_regularization)
        self._is_positive_definite = positive_definite_test
        self._inverse = inverse
        self._fallback_force_N = float(limits.min()) / self._min_jacobian
        self._zero_torque = np.zeros(limits.size)
        self._zero_torque.setflags(write=False)

    @property
    def num_velocities(self) -> int:
        """n, the number of joints (velocities) the projector expects."""
        return self._torque_limits.size

    @property
    def torque_limits_N_m(self) -> np.ndarray:
        """tau_max (n,), read-only."""
        return self._torque_limits

    @property
    def max_effective_mass_kg(self) -> float:
        """m_cap (kg)."""
        return self._max_mass_kg

    @property
    def non_finite_max_force_N(self) -> float:
        """F_m,u (N) reported when J_u is not finite.

        min_i tau_max,i / ``min_axis_jacobian_norm_m``.
        """
        return self._fallback_force_N

    def mass_matrix_is_usable(self, mass_matrix: np.ndarray) -> bool:
        """:func:`mass_matrix_is_usable` with this projector's bound and test."""
        return mass_matrix_is_usable(
            mass_matrix, self._max_condition, positive_definite_test=self._is_positive_definite
        )

    def project(
        self,
        contact_jacobian: np.ndarray,
        task_jacobian: np.ndarray,
        mass_matrix: np.ndarray,
        velocity: np.ndarray,
        axis: np.ndarray,
        posture_torque_N_m: np.ndarray,
    ) -> AxisProjection:
        """Projects the robot onto the contact axis (one factorization of M).

        Args:
            contact_jacobian: J_C (3, n), translational Jacobian of the closest
                point C, world frame (Drake: ``CalcJacobianTranslationalVelocity``
                with ``JacobianWrtVariable.kV``).
            task_jacobian: J_E (m, n), 1 <= m <= n: the task (TCP) Jacobian
                whose null space the posture torque is projected into (3 rows
                for a translational task, 6 for a spatial one).
            mass_matrix: M (n, n) (kg m^2, symmetric positive definite).
            velocity: v (n,) (rad/s).
            axis: u (3,), unit vector from C toward the obstacle, world frame.
            posture_torque_N_m: tau_0 (n,) (N m), e.g. from
                :func:`posture_torque_N_m`.

        Returns:
            The projection; see :class:`AxisProjection` and the guards in the
            module docstring.
        """
        axis_jacobian = axis @ contact_jacobian
        velocity_m_per_s = float(axis_jacobian @ velocity)
        lever = np.abs(axis_jacobian)
        max_force_N = float(np.min(self._torque_limits / np.maximum(lever, self._min_jacobian)))
        if not (math.isfinite(velocity_m_per_s) and math.isfinite(max_force_N)):
            return self._non_finite(axis_jacobian)
        status = STATUS_OK
        if float(lever.max()) < self._min_jacobian:
            status = STATUS_AXIS_DEGENERATE

        factor = None
        if self.mass_matrix_is_usable(mass_matrix):
            try:
                factor = np.linalg.cholesky(mass_matrix)
            except np.linalg.LinAlgError:  # not expected once usable
                factor = None
        if factor is None:
            return AxisProjection(
                self._max_mass_kg,
                max_force_N,
                velocity_m_per_s,
                axis_jacobian,
                self._zero_torque,
                status | STATUS_MASS_MATRIX_INVALID,
            )

        # Y = L^-1 [J_E^T, J_u^T, tau_0]; G = Y^T Y = R^T M^-1 R holds every
        # quadratic form needed below.
        num_task_rows = task_jacobian.shape[0]
        right_hand_sides = np.concatenate(
            (task_jacobian, axis_jacobian[np.newaxis], posture_torque_N_m[np.newaxis])
        ).T
        solved = np.linalg.solve(factor, right_hand_sides)
        gram = solved.T @ solved

        inverse_mass = float(gram[num_task_rows, num_task_rows])
        if inverse_mass * self._max_mass_kg < 1.0:
            inverse_mass = 1.0 / self._max_mass_kg
            status |= STATUS_AXIS_DEGENERATE
        effective_mass_kg = 1.0 / inverse_mass

        task_gram = gram[:num_task_rows, :num_task_rows]
        # The tiny absolute term keeps a zero task Jacobian (no task) solvable.
        ridge = self._regularization * float(np.trace(task_gram)) / num_task_rows + 1e-300
        task_gram.flat[:: num_task_rows + 1] += ridge
        try:
            task_multiplier = np.linalg.solve(task_gram, gram[:num_task_rows, num_task_rows + 1])
        except np.linalg.LinAlgError:
            return AxisProjection(
                effective_mass_kg,
                max_force_N,
                velocity_m_per_s,
                axis_jacobian,
                self._zero_torque,
                status | STATUS_MASS_MATRIX_INVALID,
            )
        null_space_torque = posture_torque_N_m - task_multiplier @ task_jacobian
        if not (math.isfinite(effective_mass_kg) and np.isfinite(null_space_torque).all()):
            return self._non_finite(axis_jacobian)
        return AxisProjection(
            effective_mass_kg,
            max_force_N,
            velocity_m_per_s,
            axis_jacobian,
            null_space_torque,
            status,
        )

    def _non_finite(self, axis_jacobian: np.ndarray) -> AxisProjection:
        if np.isfinite(axis_jacobian).all():
            lever = np.maximum(np.abs(axis_jacobian), self._min_jacobian)
            max_force_N = float(np.min(self._torque_limits / lever))
        else:
            max_force_N = self._fallback_force_N
        return AxisProjection(
            self._max_mass_kg,
            max_force_N,
            0.0,
            np.nan_to_num(axis_jacobian, nan=0.0, posinf=0.0, neginf=0.0),
            self._zero_torque,
            STATUS_NON_FINITE_INPUT,
        )


def posture_torque_N_m(
    position: np.ndarray,
    velocity: np.ndarray,
    posture_position: np.ndarray,
    stiffness_N_m_per_rad: float,
    damping_N_m_s_per_rad: float,
) -> np.ndarray:
    """Joint-space posture torque tau_0 = k_q (q_0 - q) - b_q v.

    Args:
        position: q (n,) (rad).
        velocity: v (n,) (rad/s).
        posture_position: q_0 (n,) (rad), the preferred posture.
        stiffness_N_m_per_rad: k_q (N m/rad), >= 0 (0: damping only).
        damping_N_m_s_per_rad: b_q (N m s/rad), >= 0.

    Returns:
        tau_0 (n,) (N m); project it with :meth:`ContactAxisProjector.project`.
    """
    return stiffness_N_m_per_rad * (posture_position - position) - damping_N_m_s_per_rad * velocity


def axis_impedance_force_N(
    position_error_m: np.ndarray,
    velocity_m_per_s: np.ndarray,
    axis: np.ndarray,
    stiffness_N_per_m: float,
    damping_N_s_per_m: float,
    axis_stiffness_N_per_m: float,
    axis_damping_N_s_per_m: float,
) -> np.ndarray:
    """Task force with the nominal impedance orthogonal to u and (k_u, b_u) along it.

    F = k_p e + (k_u - k_p) u (u . e) - b_p xdot - (b_u - b_p) u (u . xdot).

    Args:
        position_error_m: e = x_ref - x (3,) (m) of the TCP.
        velocity_m_per_s: xdot (3,) (m/s) of the TCP.
        axis: u (3,), unit.
        stiffness_N_per_m: k_p (N/m), nominal, orthogonal to u.
        damping_N_s_per_m: b_p (N s/m), nominal, orthogonal to u.
        axis_stiffness_N_per_m: k_u (N/m), the axis law's stiffness.
        axis_damping_N_s_per_m: b_u (N s/m), the axis law's damping.

    Returns:
        F (3,) (N), world frame.
    """
    along = (axis_stiffness_N_per_m - stiffness_N_per_m) * float(axis @ position_error_m) - (
        axis_damping_N_s_per_m - damping_N_s_per_m
    ) * float(axis @ velocity_m_per_s)
    return (
        stiffness_N_per_m * position_error_m - damping_N_s_per_m * velocity_m_per_s + along * axis
    )


def axis_force_with_orthogonal_impedance_N(
    position_error_m: np.ndarray,
    velocity_m_per_s: np.ndarray,
    axis: np.ndarray,
    stiffness_N_per_m: float,
    damping_N_s_per_m: float,
    axis_force_N: float,
) -> np.ndarray:
    """Task force F = (I - u u^T)(k_p e - b_p xdot) + u F_u.

    Equal to :func:`axis_impedance_force_N` when
    F_u = k_u (u . e) - b_u (u . xdot).

    Args:
        position_error_m: e = x_ref - x (3,) (m) of the TCP.
        velocity_m_per_s: xdot (3,) (m/s) of the TCP.
        axis: u (3,), unit.
        stiffness_N_per_m: k_p (N/m), nominal, orthogonal to u.
        damping_N_s_per_m: b_p (N s/m), nominal, orthogonal to u.
        axis_force_N: F_u (N), the axis law's force along u.

    Returns:
        F (3,) (N), world frame.
    """
    nominal = stiffness_N_per_m * position_error_m - damping_N_s_per_m * velocity_m_per_s
    return nominal + (axis_force_N - float(axis @ nominal)) * axis


def task_joint_torque_N_m(
    task_jacobian: np.ndarray, task_force: np.ndarray, null_space_torque_N_m: np.ndarray
) -> np.ndarray:
    """tau = J_E^T F + N^T tau_0 (without gravity compensation).

    Args:
        task_jacobian: J_E (m, n), the rows matching ``task_force`` (3 for a
            force, 6 for a Drake spatial Jacobian with [moment; force]).
        task_force: F (m,) (N, or [N m; N]).
        null_space_torque_N_m: N^T tau_0 (n,) from
            :meth:`ContactAxisProjector.project`.

    Returns:
        tau (n,) (N m). Add gravity compensation; the plant clamps to the
        effort limits.
    """
    return task_force @ task_jacobian + null_space_torque_N_m


class MultiAxisProjection(NamedTuple):
    """The robot's quantities along N contact axes, from one factorization of M.

    Attributes:
        effective_masses_kg: m_u,i (N,) (kg), each capped like
            :attr:`AxisProjection.effective_mass_kg`.
        max_forces_N: F_m,u,i (N,) (N).
        velocities_m_per_s: v_u,i = J_u,i v (N,) (m/s), approach positive.
        null_space_torque_N_m: N^T tau_0 (n,) (N m) for the task Jacobian.
        status: Bitwise OR of the ``STATUS_*`` flags over all axes.
        axis_jacobians: J_u,i (N, n).
        mobilities: (M^-1 J_u,i^T)^T (N, n): the joint acceleration per
            newton along u_i (zero where M is unusable).
    """

    effective_masses_kg: np.ndarray
    max_forces_N: np.ndarray
    velocities_m_per_s: np.ndarray
    null_space_torque_N_m: np.ndarray
    status: int
    axis_jacobians: np.ndarray
    mobilities: np.ndarray


def mass_matrix_is_usable(
    mass_matrix: np.ndarray,
    max_condition: float,
    *,
    positive_definite_test: Callable[[np.ndarray, float], bool] = numpy_is_positive_definite,
) -> bool:
    """Whether M is finite, symmetric positive definite and cond(M) <= max_condition.

    The test is lambda_min((M + M^T) / 2) >= trace(M) / max_condition: the
    trace bounds lambda_max from above, so an accepted M has cond(M) <=
    max_condition (an M within a factor n of the bound may be refused, the
    safe side). Only the symmetric part counts, as in a Cholesky factor of
    the lower triangle, so a mass matrix from another library that is
    symmetric only to rounding is accepted. One call of
    ``positive_definite_test`` does it: Drake's ``IsPositiveDefinite``
    (Eigen's self-adjoint eigensolver) took 10 us in the arm simulation
    against 37 us for numpy's Cholesky factor (whose Python wrapper and
    LAPACK path cost more than the 7 x 7 arithmetic), so the arm passes
    Drake's; the default is :func:`numpy_is_positive_definite`.

    Args:
        mass_matrix: M (n, n).
        max_condition: The bound on cond(M), > 1.
        positive_definite_test: ``(matrix, tolerance) -> bool``, Drake's
            ``IsPositiveDefinite`` semantics (see :class:`ContactAxisProjector`).

    Returns:
        True if M may be used; never raises for non-finite entries.
    """
    trace = float(mass_matrix.trace())
    if not 0.0 < trace < math.inf:  # NaN or infinite, or not positive definite
        return False
    try:
        # Scaled to trace 1, every eigenvalue is <= 1, so Drake's tolerance
        # test (lambda_min >= tol max(1, |lambda|_max)) reads lambda_min >= tol.
        return bool(
            positive_definite_test(
                (mass_matrix + mass_matrix.T) * (0.5 / trace), 1.0 / max_condition
            )
        )
    except (RuntimeError, np.linalg.LinAlgError):  # an infinite or NaN entry
        return False


def _unusable_mass_matrix(
    count, cap_kg, max_forces, velocities, projector, status, axis_jacobians
) -> MultiAxisProjection:
    """The guard of an unusable M: m_cap on every axis, no mobility, no posture term."""
    return MultiAxisProjection(
        np.full(count, cap_kg),
        max_forces,
        velocities,
        projector._zero_torque,
        status | STATUS_MASS_MATRIX_INVALID,
        axis_jacobians,
        np.zeros_like(axis_jacobians),
    )


def project_axes(
    projector: ContactAxisProjector,
    contact_jacobians: np.ndarray,
    task_jacobian: np.ndarray,
    mass_matrix: np.ndarray,
    velocity: np.ndarray,
    axes: np.ndarray,
    posture_torque_N_m: np.ndarray,
) -> MultiAxisProjection:
    """:meth:`ContactAxisProjector.project` for N axes, sharing one inverse of M.

    An arm has one contact axis per obstacle; every tick needs m_u, F_m,u and
    v_u on each of them, and M^-1 J_u^T (the joint acceleration per unit
    force along u, :attr:`MultiAxisProjection.mobilities`). Small numpy calls
    dominate a 1 kHz Python controller, so this path tests M once
    (:func:`mass_matrix_is_usable`, as ``project`` does), inverts it and the
    regularized task Gram matrix with the projector's ``inverse`` (the arm
    passes Drake's ``inv``, Eigen) and forms every quantity with a few matrix
    products. Inside the arm simulation numpy's
    ``cholesky``, ``inv`` and ``solve`` cost 21-37 us each (4-6 us in a warm
    loop: the plant's step evicts their code from the caches), Drake's
    ``inv`` and ``IsPositiveDefinite`` 6-10 us; line-profiled there, this
    function went from 154 to 95 us a tick. The guards are those of
    ``project``: a degenerate axis gets m_cap, an unusable M gives m_cap on
    every axis, zero mobilities and no posture torque, non-finite input
    gives v_u = 0, m_cap and no posture torque.

    Args:
        projector: The torque limits and guard thresholds.
        contact_jacobians: J_C,i (N, 3, n), translational Jacobians of the
            closest points, world frame.
        task_jacobian: J_E (m, n), the task (TCP) Jacobian.
        mass_matrix: M (n, n).
        velocity: v (n,) (rad/s).
        axes: u_i (N, 3), unit vectors from the robot toward each obstacle.
        posture_torque_N_m: tau_0 (n,) (N m).

    Returns:
        The per-axis quantities and the projected posture torque.
    """
    count = axes.shape[0]
    cap_kg = projector.max_effective_mass_kg
    limits = projector.torque_limits_N_m
    floor = projector._min_jacobian
    # J_u,i = u_i^T J_C,i for every i at once: (N, n). Few numpy calls on
    # purpose: each costs a microsecond or more.
    axis_jacobians = np.matmul(axes[:, np.newaxis, :], contact_jacobians)[:, 0, :]
    velocities = axis_jacobians @ velocity
    levers = np.abs(axis_jacobians)
    max_forces = (limits / np.maximum(levers, floor)).min(axis=1)
    if not math.isfinite(float(velocities.sum() + max_forces.sum())):
        finite = np.isfinite(axis_jacobians).all(axis=1)
        safe_forces = np.where(
            finite,
            (limits / np.maximum(np.nan_to_num(levers), floor)).min(axis=1),
            projector._fallback_force_N,
        )
        return MultiAxisProjection(
            np.full(count, cap_kg),
            safe_forces,
            np.zeros(count),
            projector._zero_torque,
            STATUS_NON_FINITE_INPUT,
            np.nan_to_num(axis_jacobians, nan=0.0, posinf=0.0, neginf=0.0),
            np.zeros_like(axis_jacobians),
        )
    status = STATUS_AXIS_DEGENERATE if float(levers.max(axis=1).min()) < floor else STATUS_OK
    if not projector.mass_matrix_is_usable(mass_matrix):
        return _unusable_mass_matrix(
            count, cap_kg, max_forces, velocities, projector, status, axis_jacobians
        )
    inverse = projector._inverse
    try:
        inverse_mass = inverse(mass_matrix)
    except np.linalg.LinAlgError:  # numpy's inverse; not expected once M is usable
        return _unusable_mass_matrix(
            count, cap_kg, max_forces, velocities, projector, status, axis_jacobians
        )
    mobilities = axis_jacobians @ inverse_mass  # rows: (M^-1 J_u,i^T)^T
    diagonal = (mobilities * axis_jacobians).sum(axis=1)  # J_u M^-1 J_u^T
    if float(diagonal.min()) * cap_kg < 1.0:
        status |= STATUS_AXIS_DEGENERATE
    masses = 1.0 / np.maximum(diagonal, 1.0 / cap_kg)
    # N^T tau_0 = tau_0 - J_E^T Lambda_E J_E M^-1 tau_0.
    task_mobility = task_jacobian @ inverse_mass
    task_gram = task_mobility @ task_jacobian.T
    rows = task_gram.shape[0]
    ridge = projector._regularization * float(task_gram.trace()) / rows + 1e-300
    task_gram.flat[:: rows + 1] += ridge
    try:
        multiplier = inverse(task_gram) @ (task_mobility @ posture_torque_N_m)
    except np.linalg.LinAlgError:  # the ridge keeps it regular; numpy's inverse only
        return _unusable_mass_matrix(
            count, cap_kg, max_forces, velocities, projector, status, axis_jacobians
        )
    null_space_torque = posture_torque_N_m - multiplier @ task_jacobian
    if not math.isfinite(float(masses.sum() + null_space_torque.sum() + mobilities.sum())):
        return MultiAxisProjection(
            np.full(count, cap_kg),
            max_forces,
            np.zeros(count),
            projector._zero_torque,
            STATUS_NON_FINITE_INPUT,
            axis_jacobians,
            np.zeros_like(axis_jacobians),
        )
    return MultiAxisProjection(
        masses, max_forces, velocities, null_space_torque, status, axis_jacobians, mobilities
    )
