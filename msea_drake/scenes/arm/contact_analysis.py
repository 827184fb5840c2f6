"""The arm job's contact analysis: each contact's region, closing speed, peaks and pressure.

:func:`analyse_contact` judges one contact against ISO/TS 15066 (body
region, transient and quasi-static limits, the impact model's prediction),
:func:`contact_pressure` reads its area and pressure from the hydroelastic
contact surfaces, and :func:`clamping_metrics` the clamp case's steady force,
time to stop and pressure. Moved from ``msea_drake.scenes.arm.job``, which
re-exports them.
"""

import math

import numpy as np

from msea_drake.core.contact import (
    clamping_force_bound_N,
    energy_equivalent_stiffness_N_per_m,
    hydroelastic_contact_coefficient_N_per_m2,
    linear_impact_peak_force_N,
    quadratic_impact_peak_force_N,
    reduced_mass_kg,
    surface_curvature_tensor_per_m,
)
from msea_drake.metrics import STAGE_NAMES
from msea_drake.scenes.arm.contact_pairs import closest_contact_pair, robot_contact_surfaces
from msea_drake.scenes.arm.handles import ArmDiagram
from msea_drake.scenes.arm.run_log import ArmRunLog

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
#: sliding contacts lose energy to friction and peak lower, slower ones are
#: pushes whose peak the controller's and the hold's forces set).
MAX_SLIDING_RATIO = 0.5
#: A contact's force from this long after the touch (s) on is judged
#: against the region's quasi-static limit (our reading of ISO/TS 15066's
#: transient phase; docs/people.md).
QUASI_STATIC_AFTER_S = 0.5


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
