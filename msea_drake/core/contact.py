"""Contact stiffness of two bodies in series, eq. (3).

The paper aggregates the robot's and the obstacle's material stiffnesses as
two springs in series, k_m = (1/k_R + 1/k_O)^-1. Drake's point contact
combines per-geometry stiffnesses the same way, so a scene gives each body
its own k so that the pair yields the paper's k_m.
"""

import math

import numpy as np

from msea_drake.core.validation import require_positive

#: Drake's ``MultibodyPlantConfig.contact_model`` values a scene accepts.
CONTACT_MODELS = ("point", "hydroelastic", "hydroelastic_with_fallback")
#: Drake's ``MultibodyPlantConfig.discrete_contact_approximation`` values.
DISCRETE_CONTACT_APPROXIMATIONS = ("lagged", "similar", "sap")


def series_stiffness_N_per_m(
    robot_stiffness_N_per_m: float, obstacle_stiffness_N_per_m: float
) -> float:
    """Aggregated material stiffness of two springs in series, eq. (3).

    Args:
        robot_stiffness_N_per_m: k_R (N/m), > 0.
        obstacle_stiffness_N_per_m: k_O (N/m), > 0.

    Returns:
        k_m = (1/k_R + 1/k_O)^-1 (N/m).
    """
    k_R = require_positive("robot_stiffness_N_per_m", robot_stiffness_N_per_m)
    k_O = require_positive("obstacle_stiffness_N_per_m", obstacle_stiffness_N_per_m)
    return k_R * k_O / (k_R + k_O)


def split_contact_stiffness_N_per_m(
    contact_stiffness_N_per_m: float, robot_to_obstacle_ratio: float = 1.0
) -> tuple[float, float]:
    """Per-body stiffnesses k_R, k_O whose series combination (eq. (3)) is k_m.

    With rho = k_R / k_O: k_R = k_m (1 + rho), k_O = k_m (1 + 1/rho).

    Args:
        contact_stiffness_N_per_m: k_m (N/m), > 0.
        robot_to_obstacle_ratio: rho = k_R / k_O (dimensionless), > 0.

    Returns:
        (k_R, k_O) in N/m.
    """
    k_m = require_positive("contact_stiffness_N_per_m", contact_stiffness_N_per_m)
    rho = require_positive("robot_to_obstacle_ratio", robot_to_obstacle_ratio)
    return k_m * (1.0 + rho), k_m * (1.0 + 1.0 / rho)


def hydroelastic_modulus_Pa(
    contact_stiffness_N_per_m: float, contact_area_m2: float, thickness_m: float
) -> float:
    """The hydroelastic modulus E that gives a flat contact the stiffness k.

    A rigid flat face of area A pressed a depth delta into a compliant box
    whose smallest half-size is h sees the pressure E delta / h over A, so
    k = E A / h and E = k h / A.

    Args:
        contact_stiffness_N_per_m: the wanted k (N/m), > 0.
        contact_area_m2: A (m^2), > 0.
        thickness_m: h (m), > 0.

    Returns:
        E (Pa).
    """
    k = require_positive("contact_stiffness_N_per_m", contact_stiffness_N_per_m)
    area = require_positive("contact_area_m2", contact_area_m2)
    return k * require_positive("thickness_m", thickness_m) / area


# ------------------------------------------------------------------ impacts
# ISO/TS 15066's transient contact is a two-mass, one-spring impact: the
# robot (m_u along the contact axis) and the body region (m_H) close at v and
# meet a linear spring k, so the peak force is F = v sqrt(mu k) with the
# reduced mass mu = m_u m_H / (m_u + m_H). The simulated contact need not be
# a linear spring: Drake's hydroelastic contact between curved bodies grows
# as F = c delta^2 (see below). The functions here give the peak of either
# law and the linear stiffness an ISO comparison must then use.


def reduced_mass_kg(robot_mass_kg: float, human_mass_kg: float) -> float:
    """mu = m_u m_H / (m_u + m_H) (kg).

    Args:
        robot_mass_kg: m_u (kg), > 0, the robot's effective mass along u.
        human_mass_kg: m_H (kg), > 0, the body region's effective mass.
    """
    m_u = require_positive("robot_mass_kg", robot_mass_kg)
    m_H = require_positive("human_mass_kg", human_mass_kg)
    return m_u * m_H / (m_u + m_H)


def linear_impact_peak_force_N(
    closing_speed_m_per_s: float, reduced_mass_kg: float, stiffness_N_per_m: float
) -> float:
    """ISO/TS 15066's transient peak F = v sqrt(mu k) (N) of a linear spring.

    Args:
        closing_speed_m_per_s: v (m/s), >= 0, the relative speed along u.
        reduced_mass_kg: mu (kg), > 0.
        stiffness_N_per_m: k (N/m), > 0.
    """
    v = closing_speed_m_per_s
    if not v >= 0.0:
        raise ValueError(f"closing_speed_m_per_s = {v!r} is out of range: it must be >= 0")
    mu = require_positive("reduced_mass_kg", reduced_mass_kg)
    return v * (mu * require_positive("stiffness_N_per_m", stiffness_N_per_m)) ** 0.5


def quadratic_impact_peak_force_N(
    closing_speed_m_per_s: float, reduced_mass_kg: float, coefficient_N_per_m2: float
) -> float:
    """Peak force (N) of an impact on a contact F = c delta^2 (no dissipation).

    At the peak the relative kinetic energy 1/2 mu v^2 is stored,
    c delta^3 / 3, so F = (3/2 mu v^2 sqrt(c))^(2/3).

    Args:
        closing_speed_m_per_s: v (m/s), >= 0.
        reduced_mass_kg: mu (kg), > 0.
        coefficient_N_per_m2: c (N/m^2), > 0.
    """
    v = closing_speed_m_per_s
    if not v >= 0.0:
        raise ValueError(f"closing_speed_m_per_s = {v!r} is out of range: it must be >= 0")
    mu = require_positive("reduced_mass_kg", reduced_mass_kg)
    c = require_positive("coefficient_N_per_m2", coefficient_N_per_m2)
    return (1.5 * mu * v * v * c**0.5) ** (2.0 / 3.0)


def energy_equivalent_stiffness_N_per_m(
    closing_speed_m_per_s: float, reduced_mass_kg: float, coefficient_N_per_m2: float
) -> float:
    """The k with which F = v sqrt(mu k) gives the peak of F = c delta^2.

    The linear spring that stores the same energy, 1/2 mu v^2, at the same
    peak force F: k = F^2 / (mu v^2) = (3/2)^(4/3) c^(2/3) (mu v^2)^(1/3). It
    depends on the impact energy: a quadratic contact is soft at first and
    stiffens as it is pressed.

    Args:
        closing_speed_m_per_s: v (m/s), > 0.
        reduced_mass_kg: mu (kg), > 0.
        coefficient_N_per_m2: c (N/m^2), > 0.
    """
    v = require_positive("closing_speed_m_per_s", closing_speed_m_per_s)
    mu = require_positive("reduced_mass_kg", reduced_mass_kg)
    c = require_positive("coefficient_N_per_m2", coefficient_N_per_m2)
    return 1.5 ** (4.0 / 3.0) * c ** (2.0 / 3.0) * (mu * v * v) ** (1.0 / 3.0)


def surface_curvature_tensor_per_m(normal, radius_m: float, axis=None):
    """Curvature tensor (3 x 3, 1/m) of a sphere or a cylinder at a surface point.

    In the tangent plane of the unit outward normal n: a sphere of radius r
    curves by 1/r in every direction, (I - n n^T) / r; a cylinder of radius
    r with axis a curves by 1/r across the axis and not along it,
    (I - n n^T - t t^T) / r with t the unit axis projected on the plane.

    Args:
        normal: n (3,), unit.
        radius_m: r (m), > 0.
        axis: None for a sphere (a capsule's cap), else the cylinder's
            axis a (3,).

    Returns:
        The symmetric 3 x 3 tensor (1/m).
    """
    n = np.asarray(normal, dtype=float)
    tangent_projector = np.eye(3) - np.outer(n, n)
    curvature = 1.0 / require_positive("radius_m", radius_m)
    if axis is None:
        return tangent_projector * curvature
    t = tangent_projector @ np.asarray(axis, dtype=float)
    length = float(np.linalg.norm(t))
    if not length > 1e-9:
        # The axis along the normal: only a cap's rim can touch like that.
        return tangent_projector * curvature
    t /= length
    return (tangent_projector - np.outer(t, t)) * curvature


def hydroelastic_contact_coefficient_N_per_m2(
    modulus_Pa: float, compliant_radius_m: float, curvature_tensor_per_m
) -> float:
    """c (N/m^2) of F = c delta^2 for a rigid body pressed into a compliant capsule.

    Drake's pressure field in a compliant sphere or capsule of radius R
    rises linearly from 0 at the surface to E on the centre (line):
    p = E h / R at depth h. Pressed a depth delta, the rigid surface inside
    the compliant one is (small penetration) the patch where the depth
    h = delta - (kappa_1 x^2 + kappa_2 y^2) / 2 > 0, kappa_1,2 the principal
    curvatures of the two surfaces' summed curvature tensors. Integrating
    p over that ellipse gives F = pi E delta^2 / (R sqrt(kappa_1 kappa_2)).
    Two cylinders (rigid r, compliant R) crossing at an angle theta give
    c = pi E sqrt(r / R) / sin(theta); a rigid cylinder r across a compliant
    sphere cap R gives c = pi E / sqrt(1 + R / r).

    Args:
        modulus_Pa: E (Pa), > 0, of the compliant capsule.
        compliant_radius_m: R (m), > 0, its radius.
        curvature_tensor_per_m: the sum of both surfaces'
            :func:`surface_curvature_tensor_per_m` at the contact (3 x 3).

    Returns:
        c (N/m^2); inf if the summed curvature vanishes in a direction
        (parallel cylinders: a line contact, not quadratic).
    """
    E = require_positive("modulus_Pa", modulus_Pa)
    R = require_positive("compliant_radius_m", compliant_radius_m)
    tensor = np.asarray(curvature_tensor_per_m, dtype=float)
    if not np.isfinite(tensor).all():
        raise ValueError(f"curvature_tensor_per_m = {tensor!r} is not allowed: it must be finite")
    eigenvalues = np.linalg.eigvalsh(tensor)
    # One eigenvalue is the normal's (0); the other two are kappa_1, kappa_2.
    kappa_1, kappa_2 = eigenvalues[-2], eigenvalues[-1]
    if not kappa_1 > 0.0:
        return math.inf
    return math.pi * E / (R * math.sqrt(kappa_1 * kappa_2))


def clamping_force_bound_N(
    controller_stiffness_N_per_m: float,
    contact_stiffness_N_per_m: float,
    safe_energy_J: float,
) -> float:
    """The steady clamping force eq. (20) allows: sqrt(2 k_eff E_SAFE) (N).

    At rest (v = 0) eq. (20) keeps the spring energy along u at
    1/2 k e^2 <= E_SAFE with k <= k_0, so the controller's force F = k e
    obeys F^2 = k (k e^2) <= 2 k E_SAFE. The robot presses the clamped body
    through the contact spring k_c in series: the chain from x_V to the
    table stores F^2 / (2 k_eff), k_eff = (1/k + 1/k_c)^-1 (eq. (3)'s
    series law), and F <= sqrt(2 k_eff E_SAFE) is the bound with that whole
    chain's energy within E_SAFE, 1 / sqrt(1 + k / k_c) of eq. (20)'s own
    (docs/interpretation.md: within 0.7 % for k <= 1000 N/m on the hand's
    75 N/mm).

    Args:
        controller_stiffness_N_per_m: k along u (N/m), > 0: the applied one
            (the tight bound at the current state) or k_0 (the bound at any
            state).
        contact_stiffness_N_per_m: k_c (N/m), > 0 (the body region's k).
        safe_energy_J: E_SAFE (J), > 0.

    Returns:
        sqrt(2 k_eff E_SAFE) (N).
    """
    stiffness = series_stiffness_N_per_m(controller_stiffness_N_per_m, contact_stiffness_N_per_m)
    return math.sqrt(2.0 * stiffness * require_positive("safe_energy_J", safe_energy_J))
