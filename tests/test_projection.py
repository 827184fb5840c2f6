"""Contact-axis projection: closed-form oracles, the identity case, guards, Drake cross-check."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.math import IsPositiveDefinite, inv

from msea_drake.core.projection import (
    STATUS_AXIS_DEGENERATE,
    STATUS_MASS_MATRIX_INVALID,
    STATUS_NON_FINITE_INPUT,
    STATUS_OK,
    ContactAxisProjector,
    axis_force_with_orthogonal_impedance_N,
    axis_impedance_force_N,
    mass_matrix_is_usable,
    numpy_is_positive_definite,
    posture_torque_N_m,
    project_axes,
    task_joint_torque_N_m,
)

# The Eigen-backed test and inverse the arm's controller passes in (the core
# defaults to numpy's); every guard must read the same with either.
LINEAR_ALGEBRA = {
    "numpy": {},
    "drake": {"positive_definite_test": IsPositiveDefinite, "inverse": inv},
}

# Planar 2-link arm in the world x-y plane, point masses at the link ends.
L1_M, L2_M = 0.7, 0.5
M1_KG, M2_KG = 3.0, 2.0
TAU_MAX = np.array([40.0, 15.0])


def two_link_mass_matrix(q2: float) -> np.ndarray:
    c2 = math.cos(q2)
    m11 = (M1_KG + M2_KG) * L1_M**2 + M2_KG * L2_M**2 + 2 * M2_KG * L1_M * L2_M * c2
    m12 = M2_KG * L2_M**2 + M2_KG * L1_M * L2_M * c2
    return np.array([[m11, m12], [m12, M2_KG * L2_M**2]])


def two_link_jacobian(q1: float, q2: float) -> np.ndarray:
    """Translational Jacobian (3 x 2) of the end point, world frame."""
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    return np.array(
        [[-L1_M * s1 - L2_M * s12, -L2_M * s12], [L1_M * c1 + L2_M * c12, L2_M * c12], [0, 0]]
    )


def project(J, M, v=(0.0, 0.0), u=(1.0, 0.0, 0.0), tau0=(0.0, 0.0), **kwargs):
    projector = ContactAxisProjector(TAU_MAX, **kwargs)
    return projector.project(
        J, J, M, np.asarray(v, float), np.asarray(u, float), np.asarray(tau0, float)
    )


def test_two_link_elbow_at_right_angle_matches_hand_derivation():
    # q = (0, pi/2): link 1 along x, link 2 along y. Moving the end along x
    # only swings link 2 (m_u = m2); along y the whole arm translates
    # (q2dot = -q1dot, m_u = m1 + m2). Derived with the 2 x 2 adjugate.
    J = two_link_jacobian(0.0, math.pi / 2)
    M = two_link_mass_matrix(math.pi / 2)
    along_x = project(J, M, v=[0.3, -0.1], u=(1, 0, 0))
    assert along_x.status == STATUS_OK
    assert along_x.effective_mass_kg == pytest.approx(M2_KG, rel=1e-12)
    # J_u = (-l2, -l2): both joints have lever l2.
    assert along_x.max_force_N == pytest.approx(min(TAU_MAX) / L2_M, rel=1e-12)
    assert along_x.velocity_m_per_s == pytest.approx(-L2_M * (0.3 - 0.1), rel=1e-12)
    along_y = project(J, M, v=[0.3, -0.1], u=(0, 1, 0))
    assert along_y.effective_mass_kg == pytest.approx(M1_KG + M2_KG, rel=1e-12)
    # J_u = (l1, 0): joint 2 has no lever, so only joint 1 limits the force.
    assert along_y.max_force_N == pytest.approx(TAU_MAX[0] / L1_M, rel=1e-12)
    assert along_y.velocity_m_per_s == pytest.approx(L1_M * 0.3, rel=1e-12)


@pytest.mark.parametrize("q1, q2, angle", [(0.3, 1.1, 0.2), (-1.2, 2.4, 2.0), (2.0, -0.7, -1.0)])
def test_two_link_general_pose_matches_closed_form(q1, q2, angle):
    J = two_link_jacobian(q1, q2)
    M = two_link_mass_matrix(q2)
    u = np.array([math.cos(angle), math.sin(angle), 0.0])
    v = np.array([0.4, -0.9])
    result = project(J, M, v=v, u=u)
    a = u @ J
    (m11, m12), (_, m22) = M
    determinant = m11 * m22 - m12**2
    inverse_mass = (m22 * a[0] ** 2 - 2 * m12 * a[0] * a[1] + m11 * a[1] ** 2) / determinant
    assert result.effective_mass_kg == pytest.approx(1.0 / inverse_mass, rel=1e-10)
    assert result.max_force_N == pytest.approx(
        min(TAU_MAX[0] / abs(a[0]), TAU_MAX[1] / abs(a[1])), rel=1e-12
    )
    assert result.velocity_m_per_s == pytest.approx(a @ v, rel=1e-12)
    np.testing.assert_allclose(result.axis_jacobian, a, rtol=0, atol=1e-15)


def test_identity_case_slider():
    mass_kg, max_force_N = 1.0, 100.0
    projector = ContactAxisProjector([max_force_N])
    J = np.array([[1.0], [0.0], [0.0]])
    result = projector.project(
        J, J, np.array([[mass_kg]]), np.array([0.7]), np.array([1.0, 0, 0]), np.zeros(1)
    )
    assert result.status == STATUS_OK
    assert result.effective_mass_kg == pytest.approx(mass_kg, rel=1e-14)
    assert result.max_force_N == pytest.approx(max_force_N, rel=1e-14)
    assert result.velocity_m_per_s == pytest.approx(0.7, rel=1e-14)


def test_null_space_torque_is_dynamically_consistent():
    # A 1-row task (the end point's x) leaves one null-space direction: the
    # projected posture torque must cause no task acceleration,
    # J_E M^-1 (N^T tau_0) = 0, and leave a torque already in the null space
    # unchanged.
    J = two_link_jacobian(0.4, 1.3)
    M = two_link_mass_matrix(1.3)
    task = J[:1]
    projector = ContactAxisProjector(TAU_MAX)
    tau0 = np.array([5.0, -3.0])
    result = projector.project(J, task, M, np.zeros(2), np.array([1.0, 0, 0]), tau0)
    task_acceleration = task @ np.linalg.solve(M, result.null_space_torque_N_m)
    assert abs(task_acceleration[0]) < 1e-12 * np.linalg.norm(tau0)
    again = projector.project(
        J, task, M, np.zeros(2), np.array([1.0, 0, 0]), result.null_space_torque_N_m
    )
    np.testing.assert_allclose(
        again.null_space_torque_N_m, result.null_space_torque_N_m, rtol=1e-9, atol=1e-12
    )


def test_task_forces_and_torque():
    u = np.array([0.0, 0.6, 0.8])
    e = np.array([0.02, -0.01, 0.03])
    xdot = np.array([0.1, 0.2, -0.3])
    k_p, b_p, k_u, b_u = 500.0, 40.0, 120.0, 15.0
    force = axis_impedance_force_N(e, xdot, u, k_p, b_p, k_u, b_u)
    # Along u the axis gains act, orthogonal to it the nominal ones.
    assert u @ force == pytest.approx(k_u * (u @ e) - b_u * (u @ xdot), rel=1e-12)
    orthogonal = np.eye(3) - np.outer(u, u)
    np.testing.assert_allclose(
        orthogonal @ force, orthogonal @ (k_p * e - b_p * xdot), rtol=1e-12, atol=1e-15
    )
    axis_force = k_u * (u @ e) - b_u * (u @ xdot)
    np.testing.assert_allclose(
        axis_force_with_orthogonal_impedance_N(e, xdot, u, k_p, b_p, axis_force),
        force,
        rtol=1e-12,
        atol=1e-15,
    )
    J = np.arange(21.0).reshape(3, 7) / 10.0
    null = np.linspace(-1.0, 1.0, 7)
    np.testing.assert_allclose(task_joint_torque_N_m(J, force, null), J.T @ force + null)
    np.testing.assert_allclose(
        posture_torque_N_m(np.ones(2), np.array([1.0, -2.0]), np.zeros(2), 3.0, 0.5),
        [-3.5, -2.0],
    )


def test_guard_axis_jacobian_zero_on_the_base():
    J = np.zeros((3, 2))
    M = two_link_mass_matrix(1.0)
    result = project(J, M, v=[1.0, 2.0], max_effective_mass_kg=500.0)
    assert result.status & STATUS_AXIS_DEGENERATE
    assert result.effective_mass_kg == 500.0
    assert result.velocity_m_per_s == 0.0
    assert math.isfinite(result.max_force_N) and result.max_force_N > 0.0
    assert np.isfinite(result.null_space_torque_N_m).all()


def test_guard_zero_axis_vector_is_degenerate():
    J = two_link_jacobian(0.3, 0.9)
    result = project(J, two_link_mass_matrix(0.9), v=[1.0, 1.0], u=(0.0, 0.0, 0.0))
    assert result.status & STATUS_AXIS_DEGENERATE
    assert result.effective_mass_kg == 1e3


UNUSABLE_MASS_MATRICES = [
    np.zeros((2, 2)),
    np.array([[1.0, 1.0], [1.0, 1.0]]),  # singular
    np.array([[1.0, 0.0], [0.0, -1.0]]),  # indefinite
    np.diag([1.0, 1e-12]),  # ill-conditioned
    np.array([[np.nan, 0.0], [0.0, 1.0]]),
]


@pytest.mark.parametrize(
    "M", [*UNUSABLE_MASS_MATRICES, np.diag([1.0, np.inf]), np.array([[1.0, np.inf], [np.inf, 1.0]])]
)
@pytest.mark.parametrize("backend", LINEAR_ALGEBRA)
def test_mass_matrix_is_usable_refuses(M, backend):
    test = LINEAR_ALGEBRA[backend].get("positive_definite_test", numpy_is_positive_definite)
    assert not mass_matrix_is_usable(M, 1e8, positive_definite_test=test)


@settings(max_examples=300, deadline=None)
@given(
    eigenvalues=st.lists(st.floats(1e-10, 1.0) | st.floats(-1.0, -1e-10), min_size=1, max_size=7),
    seed=st.integers(0, 2**32 - 1),
    tolerance=st.floats(1e-12, 1e-1),
)
def test_numpy_positive_definite_test_matches_drakes(eigenvalues, seed, tolerance):
    """The core's default reads every symmetric matrix as Drake's IsPositiveDefinite."""
    n = len(eigenvalues)
    rotation, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(n, n)))
    M = rotation @ np.diag(eigenvalues) @ rotation.T
    M = 0.5 * (M + M.T)
    expected = IsPositiveDefinite(M, tolerance)
    if abs(min(eigenvalues) - tolerance * max(1.0, max(map(abs, eigenvalues)))) > 1e-12:
        assert numpy_is_positive_definite(M, tolerance) == expected
    asymmetric = M.copy()
    asymmetric[0, -1] += 1e-3 if n > 1 else 0.0
    if n > 1:
        assert not numpy_is_positive_definite(asymmetric, tolerance)
        assert not IsPositiveDefinite(asymmetric, tolerance)


def test_project_axes_is_the_same_with_numpys_and_drakes_linear_algebra():
    rng = np.random.default_rng(11)
    for _ in range(50):
        n = 7
        A = rng.normal(size=(n, n))
        M = A @ A.T + n * np.eye(n)
        J_C = rng.normal(size=(3, 3, n))
        axes = rng.normal(size=(3, 3))
        axes /= np.linalg.norm(axes, axis=1)[:, np.newaxis]
        args = (J_C, rng.normal(size=(6, n)), M, rng.normal(size=n), axes, rng.normal(size=n))
        results = [
            project_axes(ContactAxisProjector(np.full(n, 80.0), **kwargs), *args)
            for kwargs in LINEAR_ALGEBRA.values()
        ]
        for numpy_value, drake_value in zip(*results, strict=True):
            np.testing.assert_allclose(numpy_value, drake_value, rtol=1e-9, atol=1e-12)


def test_mass_matrix_is_usable_accepts_real_mass_matrices():
    assert mass_matrix_is_usable(two_link_mass_matrix(0.9), 1e8)
    # Symmetric only to rounding (another library's M): the symmetric part counts.
    M = two_link_mass_matrix(0.4)
    M[0, 1] += 1e-15
    assert mass_matrix_is_usable(M, 1e8)
    # cond = 1e6 passes 1e8; it fails a bound of 1e5.
    assert mass_matrix_is_usable(np.diag([1.0, 1e-6]), 1e8)
    assert not mass_matrix_is_usable(np.diag([1.0, 1e-6]), 1e5)


@settings(max_examples=200, deadline=None)
@given(
    eigenvalues=st.lists(st.floats(1e-9, 1e3), min_size=3, max_size=3),
    seed=st.integers(0, 2**32 - 1),
    max_condition=st.floats(2.0, 1e9),
)
def test_an_accepted_mass_matrix_has_the_bounded_condition(eigenvalues, seed, max_condition):
    """Accepted => cond(M) <= bound; refused only if cond(M) > bound / n."""
    rotation, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    M = rotation @ np.diag(eigenvalues) @ rotation.T
    condition = max(eigenvalues) / min(eigenvalues)
    if mass_matrix_is_usable(M, max_condition):
        assert condition <= max_condition * (1 + 1e-6)
    else:
        assert condition >= max_condition / 3 * (1 - 1e-6)


@pytest.mark.parametrize("M", UNUSABLE_MASS_MATRICES)
def test_guard_unusable_mass_matrix(M):
    J = two_link_jacobian(0.3, 0.9)
    result = project(J, M, v=[0.2, 0.1], tau0=np.array([3.0, 4.0]))
    assert result.status & STATUS_MASS_MATRIX_INVALID
    assert result.effective_mass_kg == 1e3
    np.testing.assert_array_equal(result.null_space_torque_N_m, np.zeros(2))
    # What does not need M is still exact.
    a = J[0]
    assert result.velocity_m_per_s == pytest.approx(a @ [0.2, 0.1], rel=1e-12)
    assert result.max_force_N == pytest.approx(min(TAU_MAX / np.abs(a)), rel=1e-12)


@pytest.mark.parametrize("M", UNUSABLE_MASS_MATRICES)
@pytest.mark.parametrize("backend", LINEAR_ALGEBRA)
def test_project_axes_guards_an_unusable_mass_matrix(M, backend):
    """The guards of ``project`` on every axis: m_cap, no posture torque, and
    what does not need M (v_u, F_m,u) still exact."""
    rng = np.random.default_rng(5)
    J_C = rng.normal(size=(2, 3, 2))
    axes = np.array([[1.0, 0.0, 0.0], [0.0, 0.6, 0.8]])
    v = np.array([0.2, -0.1])
    projector = ContactAxisProjector(np.full(2, 50.0), **LINEAR_ALGEBRA[backend])
    result = project_axes(projector, J_C, rng.normal(size=(2, 2)), M, v, axes, np.ones(2))
    assert result.status & STATUS_MASS_MATRIX_INVALID
    assert np.all(result.effective_masses_kg == projector.max_effective_mass_kg)
    assert not result.null_space_torque_N_m.any()
    assert not result.mobilities.any()
    for i in range(2):
        J_u = axes[i] @ J_C[i]
        assert result.velocities_m_per_s[i] == pytest.approx(J_u @ v, rel=1e-12)
        assert result.max_forces_N[i] == pytest.approx(min(50.0 / np.abs(J_u)), rel=1e-12)


def test_guard_non_finite_inputs():
    J = two_link_jacobian(0.3, 0.9)
    J[1, 0] = np.nan
    result = project(J, two_link_mass_matrix(0.9), v=[0.2, 0.1], u=(0.0, 1.0, 0.0))
    assert result.status == STATUS_NON_FINITE_INPUT
    assert result.velocity_m_per_s == 0.0
    assert result.effective_mass_kg == 1e3
    assert math.isfinite(result.max_force_N) and result.max_force_N > 0.0
    assert np.isfinite(result.axis_jacobian).all()
    np.testing.assert_array_equal(result.null_space_torque_N_m, np.zeros(2))
    nan_velocity = project(two_link_jacobian(0.3, 0.9), two_link_mass_matrix(0.9), v=[np.nan, 0.0])
    assert nan_velocity.status == STATUS_NON_FINITE_INPUT


def test_singular_task_jacobian_keeps_the_null_space_torque_bounded():
    # Outstretched arm (q2 = 0): the 2-row task Jacobian is singular.
    J = two_link_jacobian(0.5, 0.0)
    M = two_link_mass_matrix(0.0)
    tau0 = np.array([2.0, -1.0])
    result = ContactAxisProjector(TAU_MAX).project(
        J, J[:2], M, np.zeros(2), np.array([1.0, 0, 0]), tau0
    )
    bound = (1.0 + math.sqrt(np.linalg.cond(M))) * np.linalg.norm(tau0)
    assert np.linalg.norm(result.null_space_torque_N_m) <= bound


@pytest.mark.parametrize(
    "kwargs",
    [
        {"torque_limits_N_m": []},
        {"torque_limits_N_m": [1.0, 0.0]},
        {"torque_limits_N_m": [[1.0]]},
        {"torque_limits_N_m": [1.0], "max_effective_mass_kg": 0.0},
        {"torque_limits_N_m": [1.0], "min_axis_jacobian_norm_m": -1.0},
        {"torque_limits_N_m": [1.0], "max_mass_matrix_condition": 1.0},
        {"torque_limits_N_m": [1.0], "task_regularization": math.nan},
    ],
)
def test_bad_parameters_raise(kwargs):
    limits = kwargs.pop("torque_limits_N_m")
    with pytest.raises(ValueError, match=r"is not allowed|is out of range"):
        ContactAxisProjector(limits, **kwargs)


def test_panda_matches_drake_forward_dynamics():
    """m_u from CalcMassMatrix / CalcJacobianTranslationalVelocity against the
    acceleration Drake's forward dynamics gives for a unit force along u."""
    from pydrake.multibody.tree import JacobianWrtVariable

    from msea_drake.scenes.arm.world import PANDA_HOME_POSITION_RAD, make_arm_control_plant

    control = make_arm_control_plant()
    plant = control.plant
    context = plant.CreateDefaultContext()
    q = np.array(PANDA_HOME_POSITION_RAD) + np.array([0.3, 0.2, -0.4, 0.3, 0.5, -0.2, 0.1])
    v = np.array([0.1, -0.2, 0.3, 0.1, -0.4, 0.2, 0.5])
    plant.SetPositions(context, q)
    body_frame = plant.GetFrameByName("panda_link5")
    point = np.array([0.0, 0.085, -0.1])
    u = np.array([0.3, -0.8, 0.52])
    u /= np.linalg.norm(u)
    world = plant.world_frame()
    J_C = plant.CalcJacobianTranslationalVelocity(
        context, JacobianWrtVariable.kV, body_frame, point, world, world
    )
    J_E = plant.CalcJacobianSpatialVelocity(
        context, JacobianWrtVariable.kV, control.tcp_frame, np.zeros(3), world, world
    )
    M = plant.CalcMassMatrix(context)
    tau0 = np.array([1.0, -2.0, 0.5, 1.5, -0.3, 0.2, 0.1])
    result = ContactAxisProjector(control.torque_limits_N_m).project(J_C, J_E, M, v, u, tau0)
    assert result.status == STATUS_OK

    # Oracle: at v = 0 the joint torque J_u^T F gives the point an
    # acceleration along u of F / m_u (gravity cancels in the difference).
    def acceleration(torque):
        plant.get_actuation_input_port().FixValue(context, torque)
        return plant.EvalTimeDerivatives(context).get_vector().CopyToVector()[7:]

    J_u = u @ J_C
    force_N = 1.0
    delta_vdot = acceleration(force_N * J_u) - acceleration(np.zeros(7))
    assert result.effective_mass_kg == pytest.approx(force_N / (J_u @ delta_vdot), rel=1e-9)
    assert result.velocity_m_per_s == pytest.approx(J_u @ v, rel=1e-12)
    # Joints 6 and 7 do not move link 5: no lever, no limit along u.
    lever = np.abs(J_u)
    moving = lever > 0.0
    assert not moving[5:].any()
    assert result.max_force_N == pytest.approx(
        min(np.array(control.torque_limits_N_m)[moving] / lever[moving]), rel=1e-12
    )
    # The null-space torque gives the TCP no spatial acceleration.
    tcp_acceleration = J_E @ (
        acceleration(result.null_space_torque_N_m) - acceleration(np.zeros(7))
    )
    # Tolerance: the ridge (1e-12 of the mean diagonal) times cond(J_E M^-1 J_E^T).
    assert np.abs(tcp_acceleration).max() < 1e-8 * np.linalg.norm(tau0)
    # 7 joints - 6 task rows leave one null-space direction: not all is removed.
    assert np.linalg.norm(result.null_space_torque_N_m) > 1e-3
