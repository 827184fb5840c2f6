"""The arm's cases (what the scenario tests) and the claims each one makes.

A scenario's ``case`` key says which situation it builds, and so which claims
its ``summary.json`` carries:

- ``transient`` (the default, ``arm.yaml`` and the robots' scenarios): a hand
  that reaches into the sweep, is touched and leaves;
- ``hover`` (``arm_hover.yaml``): a hand that lingers 3-17 cm beside the
  sweep for the whole run, never reached by IC;
- ``clamp`` (``arm_clamp.yaml``): a hand lying on the table under the TCP,
  pressed into it (ISO/TS 15066's quasi-static contact): MSEA's peak force
  within the hand's quasi-static limit, its steady clamping force within
  sqrt(2 k_eff E_SAFE) + 10 % (eq. (20), docs/interpretation.md); IC's and
  SEA's figures next to them, without a bound;
- ``push`` (``arm_push.yaml``): the person drives into a robot that holds
  still (docs/arm.md, "A person who pushes").

Each case's claim function turns the controllers' metrics into two dicts of
``summary.json``: ``claims`` (claim -> the figure, a ratio or a normalised
value; None where it cannot be evaluated) and ``claims_hold`` (claim -> True,
False or None), judged against ``CASE_CLAIM_BOUNDS[case]``: a claim holds
when its figure is <= the bound, or < it for the names in ``STRICT_CLAIMS``.
"""

from collections.abc import Callable

from msea_drake.controllers.registry import IC, MSEA, SEA

#: The cases a scenario can name, in the order docs list them.
CASE_NAMES = ("transient", "hover", "clamp", "push")

#: Per case: claim -> its bound (the figure must be <= it, or < it for the
#: names in STRICT_CLAIMS).
CASE_CLAIM_BOUNDS = {
    "transient": {
        "msea_peak_force_over_ic": 0.5,
        "msea_closing_speed_over_ic": 0.5,
        "msea_stage3_energy_over_safe": 1.05,
        "msea_free_rmse_over_ic": 1.0,
        "msea_free_rmse_over_sea": 1.0,
        # The catch-up after Stage II (issue 19): what MSEA carries toward the
        # person in Stage I within 10 cm, against IC (transient_claims).
        "msea_stage1_near_energy_over_ic": 1.0,
        "msea_stage1_near_closing_speed_over_ic": 1.0,
    },
    "hover": {
        "msea_no_contact_rmse_over_ic": 1.2,
        "msea_peak_force_above_ic_N": 0.0,
        "msea_max_switches_per_window": 1.0,
    },
    "clamp": {
        "msea_peak_force_over_quasi_static_limit": 1.0,
        # k_eff = the applied k along u in series with the hand's k: eq.
        # (20)'s bound at the steady state itself (tight: F = sqrt(2 k E)).
        "msea_steady_force_over_eq20_bound": 1.1,
        # k_eff = k_0 in series with the hand's k: eq. (20)'s bound at any state.
        "msea_steady_force_over_k0_bound": 1.1,
    },
    "push": {
        "msea_robot_energy_stage3_over_safe": 1.05,
        "msea_peak_force_over_ic": 1.0,
    },
}

#: The window (s) of the hover case's switching claim: no more than one
#: stage switch in any window this long.
SWITCH_WINDOW_S = 0.2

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


def transient_claims(
    controllers: dict, scenario, *, paired_free_rmse: dict | None = None
) -> tuple[dict, str | None]:
    """The transient case's claims (docs/arm.md), each None where it cannot be evaluated.

    Args:
        controllers: name -> the arm's per-controller metrics
            (``msea_drake.scenes.arm.job.arm_metrics``).
        scenario: the ArmScenario run.
        paired_free_rmse: {IC: MSEA/IC, SEA: MSEA/SEA}, the free-motion
            RMSE ratios on the ticks free in both runs
            (``msea_drake.scenes.arm.job.paired_free_rmse_ratios``): the
            figures of ``msea_free_rmse_over_ic`` and ``..._over_sea``. They
            need both runs' logs; without them those two claims are not
            evaluated. The ratio of each run's own free ticks is reported
            beside them as ``msea_free_rmse_own_ticks_over_ic`` (no bound).

    Returns:
        (claim -> figure, a note or None).
    """
    ic, sea, msea = (controllers.get(name) for name in (IC, SEA, MSEA))
    claims = dict.fromkeys(CASE_CLAIM_BOUNDS["transient"])
    paired = paired_free_rmse or {}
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
        claims["msea_free_rmse_over_ic"] = paired.get(IC)
        claims["msea_free_rmse_own_ticks_over_ic"] = _ratio(
            msea["tracking_rmse_free_m"], ic["tracking_rmse_free_m"]
        )
    if sea and msea:
        claims["msea_free_rmse_over_sea"] = paired.get(SEA)
    if msea and msea["max_energy_stage3_J"] is not None:
        claims["msea_stage3_energy_over_safe"] = (
            msea["max_energy_stage3_J"] / scenario.msea.safe_energy_J
        )
    elif msea:
        notes.append("MSEA never reached Stage III")
    if ic and msea:
        # The catch-up (issue 19): MSEA's energy toward the person in Stage I
        # within 10 cm against the largest energy along u IC's spring holds
        # anywhere in its run (the comparator), and MSEA's closing
        # speed within 10 cm in the Stage I of a catch-up (after a Stage II
        # or III of the approach) against IC's at every tick within 10 cm (IC
        # has no stages: its FSM's Stage I would leave out its closest
        # ticks). On a first approach both track the same sweep in free
        # motion and MSEA, tracking it more tightly, closes up to 1.16 x
        # faster before its Stage II brakes it: that figure is reported
        # without a bound (docs/arm.md, "The catch-up after Stage II").
        claims["msea_stage1_near_energy_over_ic"] = _ratio(
            msea["stage1_near_energy_toward_J"] or 0.0, ic["max_energy_J"]
        )
        claims["msea_stage1_near_closing_speed_over_ic"] = _ratio(
            max(msea.get("catch_up_near_closing_speed_m_per_s") or 0.0, 0.0),
            ic["near_closing_speed_m_per_s"],
        )
        claims["msea_stage1_near_closing_speed_all_ticks_over_ic"] = _ratio(
            max(msea["stage1_near_closing_speed_m_per_s"] or 0.0, 0.0),
            ic["near_closing_speed_m_per_s"],
        )
    if paired_free_rmse is None and msea and (ic or sea):
        notes.append(
            "the free-motion RMSE claims compare the runs tick for tick: pass"
            " paired_free_rmse (msea_drake.scenes.arm.job.paired_free_rmse_ratios)"
        )
    missing = [name for name, value in claims.items() if value is None]
    if missing and not notes:
        notes.append(f"not evaluated: {', '.join(missing)} (controller missing)")
    return claims, ("; ".join(notes) if notes else None)


def max_switches_in_window(stage_intervals: list | None, window_s: float) -> int:
    """The largest number of stage switches within any window of ``window_s``.

    Args:
        stage_intervals: the run's ``stage_intervals`` (start_s of each
            interval after the first is a switch); None: no stages.
        window_s: the window (s).
    """
    times = [interval["start_s"] for interval in (stage_intervals or [])[1:]]
    most = 0
    for i, start in enumerate(times):
        most = max(most, sum(1 for t in times[i:] if t < start + window_s))
    return most


def hover_claims(controllers: dict, scenario) -> tuple[dict, str | None]:
    """The hover case's claims (docs/arm.md, "A hand that hovers").

    - MSEA's TCP RMSE over the contact-free ticks <= 1.2 x IC's (not the
      Stage I ticks of each run: that would leave out exactly MSEA's Stage
      II time, which is what hovering costs);
    - no contact above IC's peak (IC, in this case, touches nothing);
    - no more than one MSEA stage switch within any 0.2 s.
    """
    ic, msea = controllers.get(IC), controllers.get(MSEA)
    claims = dict.fromkeys(CASE_CLAIM_BOUNDS["hover"])
    if not (ic and msea):
        return claims, "not evaluated: the hover claims compare MSEA with IC"
    claims["msea_no_contact_rmse_over_ic"] = _ratio(
        msea["tracking_rmse_no_contact_m"], ic["tracking_rmse_no_contact_m"]
    )
    claims["msea_peak_force_above_ic_N"] = max(
        msea["peak_interaction_force_N"] - ic["peak_interaction_force_N"], 0.0
    )
    claims["msea_max_switches_per_window"] = float(
        max_switches_in_window(msea["stage_intervals"], SWITCH_WINDOW_S)
    )
    return claims, None


def clamp_claims(controllers: dict, scenario) -> tuple[dict, str | None]:
    """The clamp case's claims (docs/arm.md, "Clamping"), None where not evaluated.

    From each controller's ``clamping`` metrics
    (``msea_drake.scenes.arm.job.clamping_metrics``): MSEA's claims against
    ``CASE_CLAIM_BOUNDS["clamp"]``, and IC's and SEA's same figures
    (``ic_...``, ``sea_...``) next to them, which have no bound (IC is
    expected to break the limit).

    Args:
        controllers: name -> the arm's per-controller metrics.
        scenario: the ArmScenario run.

    Returns:
        (claim -> figure, a note or None).
    """
    del scenario  # the figures carry their bounds (clamping_metrics)
    claims = dict.fromkeys(CASE_CLAIM_BOUNDS["clamp"])
    notes = []
    for name in (MSEA, IC, SEA):
        clamping = (controllers.get(name) or {}).get("clamping")
        prefix = name.lower()
        if not clamping:
            notes.append(f"{name}: not run or nothing clamped")
            continue
        claims[f"{prefix}_peak_force_over_quasi_static_limit"] = clamping[
            "peak_force_over_quasi_static_limit"
        ]
        if clamping["first_touch_s"] is None:
            notes.append(f"{name} never touched the clamped part")
            continue
        claims[f"{prefix}_steady_force_over_eq20_bound"] = _ratio(
            clamping["steady_force_N"], clamping["eq20_force_bound_N"]
        )
        claims[f"{prefix}_steady_force_over_k0_bound"] = _ratio(
            clamping["steady_force_N"], clamping["k0_force_bound_N"]
        )
        if clamping["stop_time_s"] is None:
            notes.append(f"{name} did not stop: its steady force is the last window's mean")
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
    ic, msea = controllers.get(IC), controllers.get(MSEA)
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
    for name in (IC, SEA, MSEA):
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
    "hover": hover_claims,
    "clamp": clamp_claims,
    "push": push_claims,
}


def case_claims(
    controllers: dict, scenario, *, paired_free_rmse: dict | None = None
) -> tuple[dict, dict, str | None]:
    """The scenario's case's claims: (figures, holds, note).

    Args:
        controllers: name -> the arm's per-controller metrics.
        scenario: the ArmScenario run (its ``case`` picks the claims).
        paired_free_rmse: the transient case's paired free-motion ratios
            (:func:`transient_claims`); ignored by the other cases.
    """
    if scenario.case == "transient":
        claims, note = transient_claims(controllers, scenario, paired_free_rmse=paired_free_rmse)
    else:
        claims, note = CASE_CLAIMS[scenario.case](controllers, scenario)
    return claims, claims_hold(scenario.case, claims), note
