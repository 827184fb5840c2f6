"""Contact stiffness of two bodies in series, eq. (3).

The paper aggregates the robot's and the obstacle's material stiffnesses as
two springs in series, k_m = (1/k_R + 1/k_O)^-1. Drake's point contact
combines per-geometry stiffnesses the same way, so a scene gives each body
its own k so that the pair yields the paper's k_m.
"""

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
