"""The arm job: IC, SEA, SSM, PFL and MSEA on an arm (default our Panda) next to a person.

``run_arm(...)`` is what ``msea-drake arm`` calls. It simulates the arm
scenario (``msea_drake/scenarios/arm.yaml``) once per controller in the
identical diagram (``msea_drake.scenes.arm.diagram.build_arm_diagram``), prints a
table and writes into the output folder:

- ``summary.json``: ``{"scenario", "contact_model", "controllers": {name: M},
  "claims", "claims_note", "versions"}``. M has the paper job's fields
  (``msea_drake.metrics.run_metrics``: peak force, impulse, RMSEs, energies,
  stage times, ...) computed on the arm's signals (force: the magnitude of
  the contact force on the human; tracking error: |p_ref - p_TCP|; energy,
  k and b: along u), plus ``closing_speed_at_contact_m_per_s`` (the largest
  closing speed along u at the first touch of a contact),
  ``effective_mass_at_contact_kg`` (m_u at that touch), for SSM
  ``path_time_lag_s`` (t - sigma at the end: the path time its time scaling
  gave up) and ``path_stopped_s`` (how long the path rate was 0), and ``contacts``:
  per contact the obstacle and ISO/TS 15066 body region hit, its transient
  force limit, whether the peak respected it, and the impact model's
  prediction (:func:`analyse_contact`); ``fault_latched`` (the
  ArmTaskController met a non-finite input and commanded its safe action);
  the energy books along u of :func:`push_books` (docs/arm.md, "A person who
  pushes"): ``person_work_J`` (the person's net work on the robot over the
  contacts, also per contact), ``person_injected_work_J`` (per contact the
  largest running sum of it, summed), ``robot_energy_stage3_J`` (the
  robot-attributable energy, its largest value in Stage III),
  ``energy_books_residual_J`` and ``rebound_speed_m_per_s``;
- figures (PNG): TCP tracking error, contact force, energy along u with
  E_max and E_SAFE, k and b along u, d and its parts, MSEA's stages shaded;
- ``replay.html``: a self-contained Meshcat replay of the MSEA run (capsule
  visuals, opens offline).

Free motion (``tracking_rmse_free_m``): the ticks at which the FSM (which
runs in every controller's diagram) reports Stage I and there is no
contact: the tracking the controllers are meant to compete on. The RMSE
over every contact-free tick is ``tracking_rmse_no_contact_m``. The free-motion
claims compare MSEA with IC and SEA on the ticks free in both runs
(:func:`paired_free_rmse_ratio`).
"""

import logging
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from msea_drake.controllers.registry import IC, MSEA, SEA, linestyles, tab_colors
from msea_drake.core import push
from msea_drake.core.contact import (
    clamping_force_bound_N,
    energy_equivalent_stiffness_N_per_m,
    hydroelastic_contact_coefficient_N_per_m2,
    linear_impact_peak_force_N,
    quadratic_impact_peak_force_N,
    reduced_mass_kg,
    surface_curvature_tensor_per_m,
)
from msea_drake.core.fsm import Stage
from msea_drake.metrics import STAGE_NAMES, intervals, stage_intervals
from msea_drake.scenes.arm.cases import case_claims
from msea_drake.scenes.arm.diagram import (
    ArmDiagram,
    ArmRunLog,
    build_arm_diagram,
    closest_contact_pair,
    robot_contact_surfaces,
    simulate_arm,
)
from msea_drake.scenes.arm.scenario import (
    ARM_CONTROLLER_NAMES,
    ARM_DEFAULT_CONTROLLERS,
    ArmScenario,
)
from msea_drake.summary_json import job_summary, run_controllers, write_job_outputs

#: The controllers the arm job can run (IC, SEA, SSM, PFL, MSEA).
CONTROLLER_NAMES = ARM_CONTROLLER_NAMES

#: |F| above which a tick counts as contact (N).
CONTACT_FORCE_THRESHOLD_N = 1e-6
#: The impact peak is the first local maximum of the force after the touch,
#: at most this long after it (s). A 0.6 m/s strike on the hand peaks ~6 ms
#: after the touch, a 0.35 m/s one on the softer forearm ~25 ms after it.
IMPACT_WINDOW_S = 0.1
#: A contact is a head-on impact, the case ISO/TS 15066's frictionless
#: two-mass model describes, when it closes at least this fast (m/s) ...
MIN_IMPACT_SPEED_M_PER_S = 0.2
#: ... and slides at most this fraction of its closing speed (docs/arm.md:
#: A push's rebound is looked for this long after it ends (s).
REBOUND_WINDOW_S = 0.5
#: sliding contacts lose energy to friction and peak lower, slower ones are
#: pushes whose peak the controller's and the hold's forces set).
MAX_SLIDING_RATIO = 0.5
#: A contact's force from this long after the touch (s) on is judged
#: against the region's quasi-static limit (our reading of ISO/TS 15066's
#: transient phase; docs/people.md).
QUASI_STATIC_AFTER_S = 0.5
#: "Near the person" for the catch-up figures: the critical obstacle's
#: perceived distance dbar below this (m), as issue 19's measurement reads it.
NEAR_PERSON_M = 0.10


#: The contact surfaces (area, pressure) are evaluated every this many
#: seconds of a contact (and at its peak force): a re-posed geometry query
#: each, ~1 ms.
PRESSURE_SAMPLE_S = 0.01
#: The steady clamping force is the mean over the run's last this many
#: seconds (the clamp scenario ends pressing at rest).
STEADY_WINDOW_S = 0.5
#: The robot has stopped once its TCP moves slower than this (m/s) for the
#: rest of the run.
STOP_SPEED_M_PER_S = 0.005
#: Largest tolerated replay size (bytes).
MAX_REPLAY_BYTES = 20 * 1024 * 1024


def analyse_contact(built: ArmDiagram, log: ArmRunLog, start: int, end: int, contact_model: str):
    """One contact: body region, closing speed, peaks and the impact model.

    The closing speed along u at the first touch (tick ``start``, the state
    before the contact force acts) is v = v_u - u . v_H: the robot's closest
    point moving along u plus the body region moving toward it. The ISO/TS
    15066 transient model predicts F = v sqrt(mu k), mu = m_u m_H / (m_u +
    m_H). The k compared against is the simulated contact's own:

    - point contact: the region's k (the scene sets the per-geometry
      stiffnesses so that their series combination is exactly k);
    - hydroelastic: F = c delta^2 with c from the modulus, the compliant
      radius and the curvatures of the touching capsule parts
      (``hydroelastic_contact_coefficient_N_per_m2``), so k is the
      energy-equivalent stiffness at this impact's energy
      (``energy_equivalent_stiffness_N_per_m``), and the prediction is the
      quadratic law's peak.

    Args:
        built: the diagram the run came from (to re-pose its geometry).
        log: the run.
        start: first contact tick.
        end: one past the last contact tick.
        contact_model: the plant's contact model.

    Returns:
        A JSON-ready dict.
    """
    period_s = float(log.time_s[1] - log.time_s[0])
    forces = np.linalg.norm(log.human_forces_N[:, :, start:end], axis=1)
    obstacle_index = int(np.argmax(forces.max(axis=1)))
    obstacle = built.scene.obstacles[obstacle_index]
    region = obstacle.body_region
    total = log.contact_force_N
    window = total[start : min(end, start + max(1, round(IMPACT_WINDOW_S / period_s)))]
    falling = np.flatnonzero(np.diff(window) < 0.0)
    peak_offset = int(falling[0]) if falling.size else int(np.argmax(window))
    impact_peak_N = float(window[peak_offset])
    peak_N = float(total[start:end].max())
    # That obstacle's own axis (the critical one may be the other).
    u = log.axes[obstacle_index][:, start]
    robot_speed = float(log.contact_axes[obstacle_index][3, start])
    obstacle_velocity = log.obstacle_velocities_m_per_s[obstacle_index][:, start]
    # How far u turned between the touch and the impact peak: the two-mass
    # model assumes a fixed direction (a head-on impact), not a contact that
    # rolls over a capsule's cap.
    u_peak = log.axes[obstacle_index][:, start + peak_offset]
    turn_rad = float(np.arccos(np.clip(u @ u_peak, -1.0, 1.0)))
    closing_speed = robot_speed - float(u @ obstacle_velocity)
    effective_mass_kg = float(log.contact_axes[obstacle_index][0, start])
    mu = reduced_mass_kg(effective_mass_kg, region.effective_mass_kg)
    pair = closest_contact_pair(built, log.plant_state[:, start], obstacle_index)
    relative = pair.relative_velocity_W
    sliding = float(np.linalg.norm(relative - (relative @ u) * u))
    coefficient = None
    iso_predicted = (
        linear_impact_peak_force_N(closing_speed, mu, region.stiffness_N_per_m)
        if closing_speed > 0.0
        else 0.0
    )
    if (
        contact_model != "point"
        and pair.obstacle_modulus_Pa is not None
        and pair.robot_radius_m is not None
        and pair.obstacle_radius_m is not None
        and np.isfinite(pair.normal_W).all()
    ):
        normal = pair.normal_W
        tensor = surface_curvature_tensor_per_m(
            normal, pair.robot_radius_m, None if pair.robot_on_cap else pair.robot_axis_W
        ) + surface_curvature_tensor_per_m(
            normal, pair.obstacle_radius_m, None if pair.obstacle_on_cap else pair.obstacle_axis_W
        )
        coefficient = hydroelastic_contact_coefficient_N_per_m2(
            pair.obstacle_modulus_Pa, pair.obstacle_radius_m, tensor
        )
    if closing_speed <= 0.0:
        stiffness, predicted = None, 0.0
    elif coefficient is None:
        stiffness, predicted = region.stiffness_N_per_m, iso_predicted
    elif math.isinf(coefficient):
        stiffness, predicted = None, None
    else:
        stiffness = energy_equivalent_stiffness_N_per_m(closing_speed, mu, coefficient)
        predicted = quadratic_impact_peak_force_N(closing_speed, mu, coefficient)
    error = impact_peak_N / predicted - 1.0 if predicted else None
    limit_N = region.transient_force_limit_N
    held = total[start + round(QUASI_STATIC_AFTER_S / period_s) : end]
    held_peak_N = float(held.max()) if held.size else None
    # A part lying on the table cannot recoil: the whole contact is a clamp,
    # judged against the quasi-static limit (ISO/TS 15066's clamping case).
    parts = built.scenario.scene.human_parts
    clamped = bool(parts and parts[obstacle_index].rests_on_table)
    applicable_N = region.quasi_static_force_limit_N if clamped else limit_N
    peak_tick = start + int(np.argmax(total[start:end]))
    pressure = contact_pressure(built, log, start, end, peak_tick, obstacle_index, contact_model)
    return {
        "start_s": float(log.time_s[start]),
        "end_s": float(log.time_s[end - 1] + period_s),
        "obstacle": obstacle.name,
        "body_region": region.name,
        "robot_geometry": pair.robot_geometry,
        "robot_part": (
            "cap" if pair.robot_on_cap else "cylinder" if pair.robot_radius_m else "other"
        ),
        "obstacle_part": "cap" if pair.obstacle_on_cap else "cylinder",
        "peak_force_N": peak_N,
        "impact_peak_force_N": impact_peak_N,
        "impact_peak_time_s": float(log.time_s[start + peak_offset]),
        "axis_turn_to_peak_rad": turn_rad,
        "sliding_speed_m_per_s": sliding,
        "transient_force_limit_N": limit_N,
        "respects_transient_limit": bool(peak_N <= limit_N),
        "quasi_static_force_limit_N": region.quasi_static_force_limit_N,
        "held_peak_force_N": held_peak_N,
        "respects_quasi_static_limit": bool(
            held_peak_N is None or held_peak_N <= region.quasi_static_force_limit_N
        ),
        "clamped": clamped,
        "applicable_force_limit_N": applicable_N,
        "respects_applicable_limit": bool(peak_N <= applicable_N),
        **pressure,
        "closing_speed_m_per_s": closing_speed,
        "robot_approach_speed_m_per_s": robot_speed,
        "effective_mass_at_contact_kg": effective_mass_kg,
        "reduced_mass_kg": mu,
        "stage_at_touch": STAGE_NAMES.get(int(log.stage[start]), str(log.stage[start])),
        "iso_stiffness_N_per_m": region.stiffness_N_per_m,
        "iso_predicted_peak_force_N": iso_predicted,
        "contact_coefficient_N_per_m2": coefficient,
        "model_stiffness_N_per_m": stiffness,
        "predicted_peak_force_N": predicted,
        "impact_model_error": error,
        "head_on_impact": bool(
            closing_speed >= MIN_IMPACT_SPEED_M_PER_S
            and sliding <= MAX_SLIDING_RATIO * closing_speed
        ),
    }


def catch_up_ticks(log: ArmRunLog, perception_range_m: float) -> np.ndarray:
    """Per tick: the FSM reports Stage I after a Stage II or III of the same approach.

    The catch-up after Stage II (docs/arm.md): from a tick in Stage II or III
    until the critical obstacle is next seen beyond the perception range d_P
    (dbar >= d_P), the Stage I ticks. A first approach, in Stage I since
    the person was last out of range, is free tracking, not a catch-up.

    Args:
        log: the run.
        perception_range_m: d_P (m).
    """
    stage = np.rint(log.stage).astype(int)
    clear = log.metric["perceived_distance_m"] >= perception_range_m
    after = np.zeros(stage.size, dtype=bool)
    visited = False
    for tick in range(stage.size):
        if clear[tick]:
            visited = False
        elif stage[tick] != int(Stage.FREE_MOTION):
            visited = True
        after[tick] = visited
    return after & (stage == int(Stage.FREE_MOTION))


def near_person_figures(
    log: ArmRunLog, contact: np.ndarray, perception_range_m: float = math.inf
) -> dict:
    """What a controller carries toward the person while near, not touching.

    Near: the critical obstacle's perceived distance dbar < ``NEAR_PERSON_M``
    and no contact. The closing speed is the true one along that obstacle's
    u (v_u - u . v_H, from the plant, not the estimator's noisy one). The
    energy along u (the law's E_tot = 1/2 m_u v_u^2 + 1/2 k e^2) counts on
    the ticks that close in only: energy that moves the robot away from the
    person along u can reach them only by turning back, and then the spring
    pulls toward them, where Stage I's limit applies (docs/arm.md, "The
    catch-up after Stage II").

    Args:
        log: the run.
        contact: per tick, True where a contact force acts.
        perception_range_m: d_P (m), where an approach ends
            (:func:`catch_up_ticks`); inf: the run is one approach.

    Returns:
        ``near_energy_toward_J`` (closing ticks), ``near_energy_J`` (every
        near tick, either direction) and ``near_closing_speed_m_per_s`` over
        every near tick, ``stage1_*`` over those the FSM called Stage I,
        ``catch_up_*`` over the Stage I ticks of a catch-up
        (:func:`catch_up_ticks`) (None where there are no such ticks), and
        ``max_energy_J`` over the run.
    """
    critical = np.rint(log.task["critical_obstacle"]).astype(int)
    ticks = np.arange(critical.size)
    axes = log.axes[critical, :, ticks]
    closing = log.contact_axes[critical, 3, ticks] - np.einsum(
        "ij,ij->i", axes, log.obstacle_velocities_m_per_s[critical, :, ticks]
    )
    energy = log.telemetry["total_energy_J"]
    near = (log.metric["perceived_distance_m"] < NEAR_PERSON_M) & ~contact
    stage1 = near & (np.rint(log.stage).astype(int) == int(Stage.FREE_MOTION))
    catch_up = near & catch_up_ticks(log, perception_range_m)
    figures = {"max_energy_J": float(energy.max())}
    for prefix, mask in (("near", near), ("stage1_near", stage1), ("catch_up_near", catch_up)):
        toward = mask & (closing > 0.0)
        figures[f"{prefix}_energy_toward_J"] = float(energy[toward].max()) if toward.any() else None
        figures[f"{prefix}_energy_J"] = float(energy[mask].max()) if mask.any() else None
        figures[f"{prefix}_closing_speed_m_per_s"] = (
            float(closing[mask].max()) if mask.any() else None
        )
    return figures


def contact_pressure(built, log, start, end, peak_tick, obstacle_index, contact_model) -> dict:
    """A contact's area and pressure from the hydroelastic contact surfaces.

    The surfaces between the robot and the obstacle, re-posed at the logged
    states every ``PRESSURE_SAMPLE_S`` of the contact and at its peak force
    (``robot_contact_surfaces``). The peak pressure is the largest vertex
    value of the surfaces' pressure field e_MN; the mean pressure at the
    peak force is |F| / area there. None for point contact (no area).

    Returns:
        ``peak_pressure_Pa``, ``peak_pressure_time_s``,
        ``contact_area_at_peak_force_m2``, ``mean_pressure_at_peak_force_Pa``.
    """
    empty = {
        "peak_pressure_Pa": None,
        "peak_pressure_time_s": None,
        "contact_area_at_peak_force_m2": None,
        "mean_pressure_at_peak_force_Pa": None,
    }
    if contact_model == "point":
        return empty
    period_s = float(log.time_s[1] - log.time_s[0])
    stride = max(1, round(PRESSURE_SAMPLE_S / period_s))
    ticks = sorted({*range(start, end, stride), peak_tick})
    states = (log.plant_state[:, tick] for tick in ticks)
    surfaces = robot_contact_surfaces(built, states, obstacle_index)
    sampled = [(tick, surface) for tick, surface in zip(ticks, surfaces, strict=True) if surface]
    if not sampled:
        return empty
    tick, (_, peak_Pa) = max(sampled, key=lambda item: item[1][1])
    at_peak = dict(sampled).get(peak_tick)
    force_N = float(log.contact_force_N[peak_tick])
    return {
        "peak_pressure_Pa": peak_Pa,
        "peak_pressure_time_s": float(log.time_s[tick]),
        "contact_area_at_peak_force_m2": at_peak[0] if at_peak else None,
        "mean_pressure_at_peak_force_Pa": force_N / at_peak[0] if at_peak else None,
    }


def clamping_metrics(built: ArmDiagram, log: ArmRunLog, contacts: list) -> dict | None:
    """How a run clamps a part that lies on the table (docs/arm.md, "Clamping").

    Only when a part ``rests_on_table``; None otherwise.

    - ``steady_force_N``: the mean contact force over the last
      ``STEADY_WINDOW_S`` (the scenario ends pressing at rest);
    - ``steady_stiffness_N_per_m``: the mean k along u over that window;
    - ``eq20_force_bound_N``: sqrt(2 k_eff E_SAFE), k_eff = that k in
      series with the clamped region's k (``clamping_force_bound_N``);
      ``k0_force_bound_N`` the same with k_0 (any state's bound);
    - ``stop_time_s``: the first time after the first touch from which the
      TCP stays slower than ``STOP_SPEED_M_PER_S`` to the end (None: it
      never stops), ``time_to_stop_s`` the same from the first touch;
    - ``peak_force_N``, its ratio to the quasi-static limit, the peak
      pressure over the contacts, the stage sequence (the FSM's, which runs
      in every controller's diagram).
    """
    scenario = built.scenario
    parts = scenario.scene.human_parts
    clamped = [index for index, part in enumerate(parts) if part.rests_on_table]
    if not clamped:
        return None
    time_s = log.time_s
    period_s = float(time_s[1] - time_s[0])
    force = log.contact_force_N
    window = time_s >= time_s[-1] - STEADY_WINDOW_S + 0.5 * period_s
    region = built.scene.obstacles[clamped[0]].body_region
    if contacts:
        region = next(
            (
                built.scene.obstacles[index].body_region
                for index in clamped
                if built.scene.obstacles[index].name == contacts[0]["obstacle"]
            ),
            region,
        )
    stiffness = float(np.mean(log.telemetry["stiffness_N_per_m"][window]))
    safe_energy_J = scenario.msea.safe_energy_J
    tcp = np.array([log.task[f"tcp_{axis}_m"] for axis in "xyz"])
    speed = np.linalg.norm(np.diff(tcp, axis=1), axis=0) / period_s
    touch = np.flatnonzero(force > CONTACT_FORCE_THRESHOLD_N)
    stop_time_s = None
    if touch.size:
        moving = np.flatnonzero(speed[touch[0] :] >= STOP_SPEED_M_PER_S)
        last = touch[0] + (int(moving[-1]) + 1 if moving.size else 0)
        if last < speed.size:
            stop_time_s = float(time_s[last + 1])
    stages = np.rint(log.stage).astype(int)
    sequence = [int(stages[0])] + [int(value) for value in stages[1:][np.diff(stages) != 0]]
    pressures = [item["peak_pressure_Pa"] for item in contacts if item["peak_pressure_Pa"]]
    peak_N = float(force.max()) if force.size else 0.0
    return {
        "body_region": region.name,
        "quasi_static_force_limit_N": region.quasi_static_force_limit_N,
        "peak_force_N": peak_N,
        "peak_force_over_quasi_static_limit": peak_N / region.quasi_static_force_limit_N,
        "steady_force_N": float(np.mean(force[window])),
        "steady_stiffness_N_per_m": stiffness,
        "eq20_force_bound_N": clamping_force_bound_N(
            max(stiffness, 1e-9), region.stiffness_N_per_m, safe_energy_J
        ),
        "k0_force_bound_N": clamping_force_bound_N(
            scenario.msea.contact_stiffness_N_per_m, region.stiffness_N_per_m, safe_energy_J
        ),
        "first_touch_s": float(time_s[touch[0]]) if touch.size else None,
        "stop_time_s": stop_time_s,
        "time_to_stop_s": stop_time_s - float(time_s[touch[0]]) if stop_time_s else None,
        "peak_pressure_Pa": max(pressures) if pressures else None,
        "peak_pressure_N_per_cm2": max(pressures) * 1e-4 if pressures else None,
        "stage_sequence": "-".join(STAGE_NAMES.get(value, str(value)) for value in sequence),
    }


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


def free_motion_ticks(log: ArmRunLog) -> np.ndarray:
    """The run's free-motion ticks (T,) bool: its FSM reports Stage I, no contact."""
    contact = log.contact_force_N > CONTACT_FORCE_THRESHOLD_N
    return (np.rint(log.stage).astype(int) == int(Stage.FREE_MOTION)) & ~contact


def paired_free_rmse_ratio(log: ArmRunLog, baseline: ArmRunLog) -> float | None:
    """RMSE of |p_ref - p_TCP| of ``log`` over ``baseline``'s, on the ticks free in both.

    The paired comparison of the free-motion tracking claims (docs/arm.md,
    "The free-motion tracking claim"): each run's own free ticks differ
    (IC spends longer pressed into the hand, MSEA longer in Stage II), so
    their own-tick RMSEs weigh different moments of the same sweep. On the
    ticks at which both runs are in free motion the two errors are compared
    tick for tick.

    Args:
        log: the run judged (MSEA).
        baseline: the run it is compared with (IC or SEA), same scenario and
            control period.

    Returns:
        The ratio, or None when no tick is free in both or the baseline's
        RMSE there is 0.
    """
    if log.time_s.shape != baseline.time_s.shape:
        raise ValueError(
            "paired_free_rmse_ratio: the two runs must have the same ticks,"
            f" got {log.time_s.size} and {baseline.time_s.size}"
        )
    both = free_motion_ticks(log) & free_motion_ticks(baseline)
    if not both.any():
        return None
    ours = float(np.sqrt(np.mean(log.tcp_error_m[both] ** 2)))
    theirs = float(np.sqrt(np.mean(baseline.tcp_error_m[both] ** 2)))
    return ours / theirs if theirs > 0.0 else None


def paired_free_rmse_ratios(logs: dict) -> dict:
    """{IC: MSEA/IC, SEA: MSEA/SEA} of :func:`paired_free_rmse_ratio` for the runs present."""
    msea = logs.get(MSEA)
    if msea is None:
        return {}
    return {name: paired_free_rmse_ratio(msea, logs[name]) for name in (IC, SEA) if name in logs}


def arm_metrics(built: ArmDiagram, log: ArmRunLog, contact_model: str) -> dict:
    """The per-controller metrics of the arm's ``summary.json`` (module doc)."""
    time_s = log.time_s
    period_s = float(time_s[1] - time_s[0])
    force = log.contact_force_N
    contact = force > CONTACT_FORCE_THRESHOLD_N
    error = log.tcp_error_m
    energy = log.telemetry["total_energy_J"]
    applied_stage = np.rint(log.telemetry["applied_stage"]).astype(int)
    fsm_stage = np.rint(log.stage).astype(int)
    free = free_motion_ticks(log)
    no_contact = ~contact
    edges = np.flatnonzero(np.diff(np.concatenate(([0], contact.astype(int), [0]))))
    contacts = [
        analyse_contact(built, log, int(a), int(b), contact_model)
        for a, b in zip(edges[::2], edges[1::2], strict=True)
    ]
    fastest = max(contacts, key=lambda item: item["closing_speed_m_per_s"], default=None)
    has_stages = bool(np.any(applied_stage > 0))
    books = push_books(log, (applied_stage if has_stages else fsm_stage) == int(Stage.AT_CONTACT))
    for contact_entry, work in zip(contacts, books.pop("contact_person_work_J"), strict=True):
        contact_entry["person_work_J"] = work
    metrics = {
        "peak_interaction_force_N": float(force.max()) if force.size else 0.0,
        "contact_impulse_Ns": float(force.sum() * period_s),
        "tracking_rmse_m": float(np.sqrt(np.mean(error**2))),
        "tracking_rmse_free_m": float(np.sqrt(np.mean(error[free] ** 2))) if free.any() else None,
        "tracking_rmse_no_contact_m": float(np.sqrt(np.mean(error[no_contact] ** 2)))
        if no_contact.any()
        else None,
        "max_energy_in_contact_J": float(energy[contact].max()) if contact.any() else None,
        "max_energy_stage3_J": None,
        "stage_time_s": None,
        "stage_switches": 0,
        "min_tank_energy_J": None,
        "peak_control_force_N": float(np.abs(log.telemetry["force_N"]).max()),
        "contact_intervals_s": intervals(contact, time_s, period_s),
        "stage_intervals": None,
        "all_finite": bool(
            all(np.isfinite(values).all() for values in log.telemetry.values())
            and all(np.isfinite(values).all() for values in log.task.values())
            and np.isfinite(log.robot_position_rad).all()
            and np.isfinite(force).all()
        ),
        "fault_latched": log.fault_latched,
        "input_faults": dict(log.input_faults),
        "wall_time_s": float(log.wall_time_s),
        "sim_time_s": float(time_s[-1] - time_s[0]),
        "controller_ticks_per_step": log.ticks / log.steps if log.steps else None,
        "closing_speed_at_contact_m_per_s": fastest["closing_speed_m_per_s"] if fastest else None,
        "effective_mass_at_contact_kg": fastest["effective_mass_at_contact_kg"]
        if fastest
        else None,
        "contacts": contacts,
        "all_contacts_respect_transient_limit": all(
            item["respects_transient_limit"] for item in contacts
        ),
        **books,
        **near_person_figures(log, contact, built.scenario.estimator.perception_range_m),
        "all_contacts_respect_applicable_limit": all(
            item["respects_applicable_limit"] for item in contacts
        ),
        "clamping": clamping_metrics(built, log, contacts),
    }
    if log.time_scaling is not None:
        # SSM: how much of the path it gave up (sigma behind t at the end),
        # and how long the path stood still.
        scaling = log.time_scaling
        metrics["path_time_lag_s"] = float(time_s[-1] - scaling["path_time_s"][-1])
        metrics["path_stopped_s"] = float(np.count_nonzero(scaling["rate"] <= 0.0) * period_s)
    if has_stages:
        in_stage3 = applied_stage == int(Stage.AT_CONTACT)
        metrics["max_energy_stage3_J"] = float(energy[in_stage3].max()) if in_stage3.any() else None
        metrics["stage_time_s"] = {
            name: float(np.count_nonzero(applied_stage == value) * period_s)
            for value, name in STAGE_NAMES.items()
        }
        metrics["stage_switches"] = int(np.count_nonzero(np.diff(applied_stage)))
        metrics["min_tank_energy_J"] = float(log.telemetry["tank_energy_J"].min())
        metrics["stage_intervals"] = stage_intervals(applied_stage, time_s, period_s)
    return metrics


def comparison_table(summary: dict) -> str:
    """A fixed-width text table of the main per-controller figures."""
    rows = (
        ("peak contact force (N)", "peak_interaction_force_N", "{:.2f}"),
        ("closing speed at contact (m/s)", "closing_speed_at_contact_m_per_s", "{:.3f}"),
        ("m_u at that contact (kg)", "effective_mass_at_contact_kg", "{:.2f}"),
        ("contacts", "contacts", None),
        ("free-motion TCP RMSE (m)", "tracking_rmse_free_m", "{:.4f}"),
        ("TCP RMSE, all ticks (m)", "tracking_rmse_m", "{:.4f}"),
        ("max energy along u, Stage III (J)", "max_energy_stage3_J", "{:.3f}"),
        ("  of it the robot's, at most (J)", "robot_energy_stage3_J", "{:.3f}"),
        ("person's injected work along u (J)", "person_injected_work_J", "{:.3f}"),
        ("rebound speed after a push (m/s)", "rebound_speed_m_per_s", "{:.3f}"),
        ("all peaks within ISO transient limit", "all_contacts_respect_transient_limit", None),
        ("all peaks within applicable ISO limit", "all_contacts_respect_applicable_limit", None),
        ("wall time (s)", "wall_time_s", "{:.2f}"),
    )
    names = list(summary["controllers"])
    if any(summary["controllers"][name].get("clamping") for name in names):
        rows += (
            ("clamp: steady force (N)", "clamping.steady_force_N", "{:.2f}"),
            ("clamp: sqrt(2 k_eff E_SAFE) (N)", "clamping.eq20_force_bound_N", "{:.2f}"),
            ("clamp: time to stop (s)", "clamping.time_to_stop_s", "{:.3f}"),
            ("clamp: peak pressure (N/cm^2)", "clamping.peak_pressure_N_per_cm2", "{:.1f}"),
        )
    lines = ["".ljust(38) + "".join(name.rjust(10) for name in names)]
    for label, key, fmt in rows:
        cells = []
        for name in names:
            value = summary["controllers"][name].get(key)
            if key.startswith("clamping."):
                clamping = summary["controllers"][name].get("clamping") or {}
                value = clamping.get(key.removeprefix("clamping."))
            if key == "contacts":
                text = str(len(value))
            elif value is None:
                text = "-"
            elif isinstance(value, bool):
                text = "yes" if value else "NO"
            else:
                text = fmt.format(value)
            cells.append(text.rjust(10))
        lines.append(label.ljust(38) + "".join(cells))
    return "\n".join(lines)


#: The controllers' colours and line styles: the controller table's
#: (``msea_drake.controllers.registry``; the baselines of ISO/TS 15066's
#: modes are dashed, SSM, and dash-dotted, PFL).
COLORS = tab_colors()
STYLES = linestyles()
STAGE_COLORS = {"I": "white", "II": "#fff2b3", "III": "#f7c6c6"}


def write_figures(logs: dict, summary: dict, out_dir: Path, scenario: ArmScenario) -> list:
    """The arm figures (PNG), MSEA's stages shaded (module doc)."""
    from matplotlib.figure import Figure

    msea = summary["controllers"].get(MSEA)

    def shade(axis):
        for interval in (msea or {}).get("stage_intervals") or ():
            if interval["stage"] != "I":
                axis.axvspan(
                    interval["start_s"],
                    interval["end_s"],
                    color=STAGE_COLORS[interval["stage"]],
                    lw=0,
                    zorder=0,
                )

    def each(axis, signal, ylabel):
        for name, log in logs.items():
            axis.plot(
                log.time_s,
                signal(log),
                color=COLORS.get(name),
                ls=STYLES.get(name, "-"),
                lw=1.0,
                label=name,
            )
        axis.set_ylabel(ylabel)
        axis.set_xlabel("time (s)")
        shade(axis)

    def place_legend(axis):
        # Outside the axes, past the limit labels: never on the data.
        axis.legend(
            loc="upper left",
            bbox_to_anchor=(1.09 if axis.texts else 1.01, 1.0),
            fontsize="small",
            frameon=False,
        )

    panels = {
        "tcp_tracking_error": (
            "TCP tracking error |p_ref - p_TCP| (m)",
            lambda log: log.tcp_error_m,
        ),
        "contact_force": ("contact force on the human (N)", lambda log: log.contact_force_N),
        "energy_along_u": (
            "energy along u (J)",
            lambda log: log.telemetry["total_energy_J"],
        ),
        "stiffness_along_u": ("k along u (N/m)", lambda log: log.telemetry["stiffness_N_per_m"]),
        "damping_along_u": ("b along u (N s/m)", lambda log: log.telemetry["damping_N_s_per_m"]),
    }
    out_dir = Path(out_dir)
    paths = []
    for stem, (ylabel, signal) in panels.items():
        figure = Figure(figsize=(8, 3.2), layout="constrained")
        axis = figure.add_subplot()
        each(axis, signal, ylabel)
        if stem == "energy_along_u":
            for value, label in (
                (scenario.msea.max_energy_J, "E_max"),
                (scenario.msea.safe_energy_J, "E_SAFE"),
            ):
                axis.axhline(value, color="0.3", ls="--", lw=0.8)
                axis.annotate(label, (1.0, value), xycoords=("axes fraction", "data"), fontsize=8)
        if stem == "contact_force":
            for metrics in summary["controllers"].values():
                for contact in metrics["contacts"]:
                    axis.axhline(contact["transient_force_limit_N"], color="0.5", ls=":", lw=0.8)
        place_legend(axis)
        path = out_dir / f"{stem}.png"
        figure.savefig(path, dpi=120)
        paths.append(path)
    if MSEA in logs:
        log = logs[MSEA]
        figure = Figure(figsize=(8, 3.2), layout="constrained")
        axis = figure.add_subplot()
        for key, label in (
            ("safety_metric_m", "d, eq. (7)"),
            ("perceived_distance_m", "dbar = min(d_S, d_P)"),
            ("braking_distance_m", "d_R"),
            ("obstacle_bubble_m", "d_O"),
        ):
            axis.plot(log.time_s, log.metric[key], lw=1.0, label=label)
        axis.set_ylabel("MSEA safety metric and its parts (m)")
        axis.set_xlabel("time (s)")
        shade(axis)
        place_legend(axis)
        path = out_dir / "safety_metric.png"
        figure.savefig(path, dpi=120)
        paths.append(path)
    return paths


def write_replay(
    scenario: ArmScenario, path: Path, *, contact_model=None, controller=MSEA, meshcat=None
):
    """Records one run and saves it as a self-contained Meshcat HTML file.

    Raises:
        RuntimeError: if the file would exceed 20 MB.
    """
    from pydrake.geometry import Meshcat, MeshcatParams

    if meshcat is None:
        drake_logger = logging.getLogger("drake")
        previous = drake_logger.level
        drake_logger.setLevel(logging.WARNING)
        try:
            meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
        finally:
            drake_logger.setLevel(previous)
    built = build_arm_diagram(scenario, controller, contact_model=contact_model, meshcat=meshcat)
    from msea_drake.perception.cloud_visualizer import REPLAY_CLOUD_POINTS
    from msea_drake.scenes.arm.visualization import CLOUD_SYSTEM_NAME

    if built.diagram.HasSubsystemNamed(CLOUD_SYSTEM_NAME):
        # The depth camera's points: one object per frame (a recording
        # animates properties, not geometry), within the point budget.
        frames = math.ceil(scenario.duration_s / scenario.estimator.sample_period_s) + 1
        per_frame = max(1, REPLAY_CLOUD_POINTS // frames)
        built.diagram.GetSubsystemByName(CLOUD_SYSTEM_NAME).record_frames(per_frame)
    simulate_arm(built, record=True)
    html = meshcat.StaticHtml()
    if len(html.encode()) > MAX_REPLAY_BYTES:
        raise RuntimeError(f"replay.html would be {len(html) / 1e6:.1f} MB (more than 20 MB)")
    Path(path).write_text(html)
    return Path(path)


class ArmResult(NamedTuple):
    """What :func:`run_arm` produced: the summary, the logs and the files."""

    summary: dict
    logs: dict
    paths: list


def run_arm(
    scenario: ArmScenario,
    out_dir: Path,
    *,
    controllers: tuple[str, ...] = ARM_DEFAULT_CONTROLLERS,
    contact_model: str | None = None,
    replay: bool = True,
    figures: bool = True,
    printer=print,
) -> ArmResult:
    """Runs the arm comparison and writes summary.json, figures and the replay.

    Args:
        scenario: the arm experiment.
        out_dir: output folder (created).
        controllers: a subset of ``CONTROLLER_NAMES`` (IC, SEA, SSM, PFL,
            MSEA); default IC, SEA, MSEA.
        contact_model: overrides the scenario's ("point", "hydroelastic", ...).
        replay: write replay.html of the MSEA run (when MSEA is run).
        figures: write the figures.
        printer: where progress and the table go.

    Returns:
        The summary, the logs and the written paths.
    """
    from msea_drake.scenes.slider.scenario import scenario_to_dict

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    model = contact_model or scenario.scene.contact_model

    def run_one(name):
        built = build_arm_diagram(scenario, name, contact_model=model)
        log = simulate_arm(built)
        return log, arm_metrics(built, log, model)

    logs, metrics = run_controllers(controllers, run_one, scenario.duration_s, printer)
    claims, held, note = case_claims(
        metrics, scenario, paired_free_rmse=paired_free_rmse_ratios(logs)
    )
    summary = job_summary(
        scenario_to_dict(scenario), metrics, (claims, note), contact_model=model, case=scenario.case
    )
    summary["claims_hold"] = held
    paths = write_job_outputs(
        summary,
        comparison_table(summary),
        out_dir,
        printer,
        write_figures=(lambda: write_figures(logs, summary, out_dir, scenario))
        if figures
        else None,
        write_replay=(
            (lambda path: write_replay(scenario, path, contact_model=model))
            if replay and MSEA in controllers
            else None
        ),
    )
    return ArmResult(summary, logs, paths)
