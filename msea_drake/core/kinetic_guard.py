"""Stage III's kinetic guard: the arm's kinetic energy bounds the energy along every axis.

Eq. (20) keeps E = 1/2 m_u v_u^2 + 1/2 k e^2 within E_SAFE along the
critical axis u. On an arm u can turn within one tick: the critical part
changes, or its closest robot point C jumps (a fitted capsule's closest point
moves, another link becomes the nearest). The kinetic energy along the new
axis w at the new point P is then 1/2 m_w (w . v_P)^2, which the old axis
never saw. The falsification search found it twice (docs/campaigns.md): with
the depth camera's defaults the axis turned by 40 degrees in Stage III and
the energy along u went from 0.080 J to 0.184 J (1.32 E_SAFE) with no work
done, and under a push the critical part changed from the hand to the
forearm with 0.44 J along the new axis.

Every such axis is bounded by one number. With v_P = J_P qdot and
m_w = 1 / (w^T J_P M^-1 J_P^T w), Cauchy-Schwarz in the metric M gives

    (w^T J_P qdot)^2 <= (w^T J_P M^-1 J_P^T w) (qdot^T M qdot),

so 1/2 m_w (w . v_P)^2 <= T = 1/2 qdot^T M qdot for every point P of the arm
and every direction w. While T <= E_SAFE, a turn can bring at most E_SAFE
of kinetic energy onto the new axis, and eq. (20) re-evaluated there caps
the spring at the rest: the energy along u stays within E_SAFE whatever the
turn.

So in Stage III, while T > E_SAFE, the guard adds tau = -beta M qdot. Then
M^-1 tau = -beta qdot: every joint's velocity decays at the same rate, the
motion keeps its direction, and the power is -2 beta T (it only
dissipates). With beta = ln(T / E_SAFE) / (2 t_r), dT/dt = -2 beta T gives
d ln(T / E_SAFE) / dt = -ln(T / E_SAFE) / t_r: the excess, in logarithm,
decays with the time constant t_r (from 6 E_SAFE to 1.01 E_SAFE in 5 t_r,
and never below E_SAFE). beta is at most 1 / (2 T_R), so that the one-tick
update qdot' = qdot (1 - beta T_R) never removes more than half the speed.

Pure math (no Drake): the ArmTaskController applies it (MSEA's, in the FSM's
Stage III).
"""

import dataclasses
import math

import numpy as np

from msea_drake.core.validation import require_in_range


@dataclasses.dataclass(frozen=True)
class KineticGuardParams:
    """The guard's switch and response (module doc).

    Attributes:
        enabled: True: the guard acts (MSEA's, on the arm); False, the
            default: the paper's laws alone. Off by default because it slows
            every Stage III on the task, and on one shipped arm the lag that
            left made the Stage I catch-up reach 4.6 J and a later approach
            touch at 0.61 m/s with 2.48 E_SAFE along u
            (docs/interpretation.md, "The kinetic guard").
        response_time_s: t_r (s), in (0, 1]: the time constant of
            ln(T / E_SAFE) (module doc); 0.01 s: 10 ticks at 1 kHz.
    """

    enabled: bool = False
    response_time_s: float = 0.01

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ValueError(f"enabled = {self.enabled!r} is not allowed: it must be true or false")
        require_in_range("response_time_s", self.response_time_s, 0.0, 1.0, low_inclusive=False)


def kinetic_energy_J(mass_matrix: np.ndarray, velocity: np.ndarray) -> float:
    """T = 1/2 qdot^T M qdot (J).

    Args:
        mass_matrix: M(q) (n x n, kg m^2 or kg).
        velocity: qdot (n; rad/s or m/s).
    """
    return 0.5 * float(velocity @ (mass_matrix @ velocity))


def guard_rate_per_s(
    kinetic_energy_J: float, energy_limit_J: float, response_time_s: float, period_s: float
) -> float:
    """beta (1/s): 0 while T <= the limit, ln(T / limit) / (2 t_r) above, at most 1 / (2 T_R).

    Args:
        kinetic_energy_J: T (J).
        energy_limit_J: E_SAFE (J), > 0.
        response_time_s: t_r (s), > 0.
        period_s: T_R (s), > 0.

    Returns:
        beta >= 0; the cap for a T that is not finite (the safe side).
    """
    cap = 0.5 / period_s
    if not kinetic_energy_J <= energy_limit_J:
        if not math.isfinite(kinetic_energy_J):
            return cap
        return min(math.log(kinetic_energy_J / energy_limit_J) / (2.0 * response_time_s), cap)
    return 0.0
