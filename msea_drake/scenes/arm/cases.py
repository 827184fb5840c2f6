"""The arm's cases (what the scenario tests) and the claims each one makes.

A scenario's ``case`` key says which situation it builds, and so which claims
its ``summary.json`` carries:

- ``transient`` (the default, ``arm.yaml`` and the robots' scenarios): a hand
  that reaches into the sweep, is touched and leaves.
- ``push`` (``arm_push.yaml``): the person drives into a robot that holds
  still (docs/arm.md, "A person who pushes").

Each case's claim function turns the controllers' metrics into two dicts of
``summary.json``: ``claims`` (claim -> the figure, a ratio or a normalised
value; None where it cannot be evaluated) and ``claims_hold`` (claim -> True,
False or None), judged against ``CASE_CLAIM_BOUNDS[case]``: a claim holds
when its figure is <= the bound, or < it for the names in ``STRICT_CLAIMS``.
"""

from collections.abc import Callable

#: The cases a scenario can name, in the order docs list them.
CASE_NAMES = ("transient", "push")

#: Per case: claim -> its bound (the figure must be <= it, or < it for the
#: names in STRICT_CLAIMS).
CASE_CLAIM_BOUNDS = {
    "transient": {
        "msea_peak_force_over_ic": 0.5,
        "msea_closing_speed_over_ic": 0.5,
        "msea_stage3_energy_over_safe": 1.05,
        "msea_free_rmse_over_ic": 1.0,
        "msea_free_rmse_over_sea": 1.0,
    },
    "push": {
        "msea_robot_energy_stage3_over_safe": 1.05,
        "msea_peak_force_over_ic": 1.0,
    },
}

#: Claims that hold only strictly below their bound.
STRICT_CLAIMS = frozenset({"msea_free_rmse_over_sea"})


def _ratio(numerator, denominator):
    if numerator is None or denominator is None or not denominator > 0.0:
        return None
    return numerator / denominator


def claims_hold(case: str, claims: dict) -> dict:
    """claim -> True / False / None (not evaluated) against the case's bounds.

    Args:
        case: one of ``CASE_NAMES``.
        claims: claim -> figure (None: not evaluated).

    Returns:
        One entry per bound of the case.
    """
    held = {}
    for name, bound in CASE_CLAIM_BOUNDS[case].items():
        value = claims.get(name)
        if value is None:
            held[name] = None
        else:
            held[name] = bool(value < bound) if name in STRICT_CLAIMS else bool(value <= bound)
    return held


def transient_claims(controllers: dict, scenario) -> tuple[dict, str | None]:
    """The transient case's claims (docs/arm.md), each None where it cannot be evaluated.

    Args:
        controllers: name -> the arm's per-controller metrics
            (``msea_drake.scenes.arm.job.arm_metrics``).
        scenario: the ArmScenario run.

    Returns:
        (claim -> figure, a note or None).
    """
    ic, sea, msea = (controllers.get(name) for name in ("IC", "SEA", "MSEA"))
    claims = dict.fromkeys(CASE_CLAIM_BOUNDS["transient"])
    notes = []
    if ic and msea:
        if ic["contacts"]:
            claims["msea_peak_force_over_ic"] = _ratio(
                msea["peak_interaction_force_N"], ic["peak_interaction_force_N"]
            )
            claims["msea_closing_speed_over_ic"] = _ratio(
                msea["closing_speed_at_contact_m_per_s"] or 0.0,
                ic["closing_speed_at_contact_m_per_s"],
            )
        else:
            notes.append("IC made no contact: the contact claims are not defined")
        claims["msea_free_rmse_over_ic"] = _ratio(
            msea["tracking_rmse_free_m"], ic["tracking_rmse_free_m"]
        )
    if sea and msea:
        claims["msea_free_rmse_over_sea"] = _ratio(
            msea["tracking_rmse_free_m"], sea["tracking_rmse_free_m"]
        )
    if msea and msea["max_energy_stage3_J"] is not None:
        claims["msea_stage3_energy_over_safe"] = (
            msea["max_energy_stage3_J"] / scenario.msea.safe_energy_J
        )
    elif msea:
        notes.append("MSEA never reached Stage III")
    missing = [name for name, value in claims.items() if value is None]
    if missing and not notes:
        notes.append(f"not evaluated: {', '.join(missing)} (controller missing)")
    return claims, ("; ".join(notes) if notes else None)


def push_claims(controllers: dict, scenario) -> tuple[dict, str | None]:
    """The push case's claims (docs/arm.md, "A person who pushes").

    Bounded: MSEA's robot-attributable Stage III energy (eq. 5's energy
    along u minus the person's share, ``msea_drake.core.push``) over E_SAFE,
    and its peak contact force over IC's. Recorded next to them, per
    controller (``ic_``, ``sea_``, ``msea_``): the person's injected work
    along u (J), the robot's largest speed toward the person within
    ``REBOUND_WINDOW_S`` after a push ends (m/s) and its robot-attributable
    Stage III energy over E_SAFE (for IC and SEA: over the FSM's Stage III
    ticks).

    Args:
        controllers: name -> the arm's per-controller metrics.
        scenario: the ArmScenario run.

    Returns:
        (claim -> figure, a note or None).
    """
    ic, msea = controllers.get("IC"), controllers.get("MSEA")
    safe_J = scenario.msea.safe_energy_J
    claims = dict.fromkeys(CASE_CLAIM_BOUNDS["push"])
    notes = []
    if msea:
        if msea["robot_energy_stage3_J"] is None:
            notes.append("MSEA never reached Stage III")
        else:
            claims["msea_robot_energy_stage3_over_safe"] = msea["robot_energy_stage3_J"] / safe_J
    if ic and msea:
        claims["msea_peak_force_over_ic"] = _ratio(
            msea["peak_interaction_force_N"], ic["peak_interaction_force_N"]
        )
    for name in ("IC", "SEA", "MSEA"):
        metrics = controllers.get(name)
        if not metrics:
            continue
        prefix = name.lower()
        claims[f"{prefix}_person_injected_work_J"] = metrics["person_injected_work_J"]
        claims[f"{prefix}_rebound_speed_m_per_s"] = metrics["rebound_speed_m_per_s"]
        energy_J = metrics["robot_energy_stage3_J"]
        claims[f"{prefix}_robot_energy_stage3_over_safe"] = (
            None if energy_J is None else energy_J / safe_J
        )
    if msea and msea["rebound_speed_m_per_s"] is None:
        notes.append("the person did no work on MSEA's robot: no push")
    missing = [name for name in CASE_CLAIM_BOUNDS["push"] if claims[name] is None]
    if missing and not notes:
        notes.append(f"not evaluated: {', '.join(missing)} (controller missing)")
    return claims, ("; ".join(notes) if notes else None)


#: case -> its claim function ``f(controllers, scenario) -> (claims, note)``.
CASE_CLAIMS: dict[str, Callable] = {
    "transient": transient_claims,
    "push": push_claims,
}


def case_claims(controllers: dict, scenario) -> tuple[dict, dict, str | None]:
    """The scenario's case's claims: (figures, holds, note).

    Args:
        controllers: name -> the arm's per-controller metrics.
        scenario: the ArmScenario run (its ``case`` picks the claims).
    """
    claims, note = CASE_CLAIMS[scenario.case](controllers, scenario)
    return claims, claims_hold(scenario.case, claims), note
