"""The paper scenario's parameter tables: the values the paper states, those it does not, and
ISO/TS 15066's body regions.

``PAPER_PARAMETERS`` and ``UNSTATED_PARAMETERS`` (:class:`UnstatedParameter`:
where each lives in the scenario and why its value),
:func:`paper_parameters_table_markdown`, :func:`parameters_table_markdown`,
:func:`scenario_value` and :func:`iso_regions_table_markdown`. Moved from
``msea_drake.report``, which re-exports them.
"""

import dataclasses


@dataclasses.dataclass(frozen=True)
class UnstatedParameter:
    """A parameter the paper does not give: where it lives and why its value.

    Attributes:
        symbol: the paper's (or our) symbol, Markdown.
        key: the dotted scenario path (``Scenario.with_values`` key).
        unit: the unit, or "" for dimensionless values and choices.
        reason: why this value.
    """

    symbol: str
    key: str
    unit: str
    reason: str


#: Section V values the paper states: (symbol, scenario key, unit, the paper's value).
PAPER_PARAMETERS = (
    ("m_R", "robot.mass_kg", "kg", 1.0),
    ("x_R(0)", "robot_initial_position_m", "m", 0.0),
    ("k_m", "contact.stiffness_N_per_m", "N/m", 100.0),
    ("x_V(t) = 2 sin t: amplitude", "reference.amplitude_m", "m", 2.0),
    ("x_V(t): angular frequency", "reference.angular_frequency_rad_per_s", "rad/s", 1.0),
    ("x_O(t) = 2.5 - sin t: offset", "obstacle.path.offset_m", "m", 2.5),
    ("x_O(t): amplitude", "obstacle.path.amplitude_m", "m", -1.0),
    ("x_O(t): angular frequency", "obstacle.path.angular_frequency_rad_per_s", "rad/s", 1.0),
    ("k_0 (IC)", "ic.stiffness_N_per_m", "N/m", 100.0),
    ("b_0 (IC)", "ic.damping_N_s_per_m", "N s/m", 20.0),
    ("E_max", "msea.max_energy_J", "J", 10.0),
    ("E_SAFE", "msea.safe_energy_J", "J", 1.0),
    ("P_SAFE", "msea.safe_power_W", "W", 0.5),
    ("s(0)", "msea.initial_tank_state", "", 5.0),
    ("SEA energy limit", "sea.energy_limit_J", "J", 3.0),
    ("SEA power limit", "sea.power_limit_W", "W", 5.0),
)

UNSTATED_PARAMETERS = (
    UnstatedParameter(
        "run length",
        "duration_s",
        "s",
        "4 pi: two periods of the reference, so two contacts.",
    ),
    UnstatedParameter(
        "T_R",
        "robot.control_period_s",
        "s",
        "1 kHz, the usual rate of torque-controlled arms; d_R is rounded up to whole "
        "periods of it (eq. 9).",
    ),
    UnstatedParameter(
        "plant step",
        "contact.plant_time_step_s",
        "s",
        "must equal T_R: the controller's zero-order hold is evaluated once per plant step.",
    ),
    UnstatedParameter(
        "F_m",
        "robot.max_force_N",
        "N",
        "a_m = F_m / m_R (eq. 8); 100 m/s^2 lets the braking distance d_R stay small next "
        "to d_P at the reference's 2 m/s. It is the slider actuator's declared limit: the "
        "URDF's effort limit, which the plant clamps to, and the controller's own clamp "
        "(`TankImpedanceController(max_force_N=...)`): its force stays within +-F_m whatever "
        'F_m,u reaches it (docs/reliability.md, "The safe side under garbage").',
    ),
    UnstatedParameter(
        "j_m",
        "robot.max_jerk_m_per_s3",
        "m/s^3",
        "jerk limit of the rapid stop (Fig. 4) and of the Stage II profile (eq. 16); "
        "a_m is reached in 0.1 s.",
    ),
    UnstatedParameter(
        "T_s",
        "estimator.sample_period_s",
        "s",
        "50 Hz, a common depth-camera or lidar rate; eq. (10)'s K_t grows with it.",
    ),
    UnstatedParameter(
        "sigma",
        "sensor.noise_sigma_m",
        "m",
        "Gaussian range noise of a good time-of-flight sensor at ~1 m.",
    ),
    UnstatedParameter(
        "closest-pair search",
        "sensor.closest_pair_search",
        "",
        "with several robot geometries (the arm): search every pair each T_s and follow "
        "the closest one per tick (`every_tick`: search every tick); the ranges are always "
        "exact. No effect on the slider (one pair).",
    ),
    UnstatedParameter(
        "l + 1",
        "estimator.window_size",
        "",
        "samples in eq. (11)'s window (l = 4): 80 ms of history, short enough to follow a "
        "2 m/s closing speed.",
    ),
    UnstatedParameter(
        "sigma floor",
        "estimator.noise_sigma_floor_m",
        "m",
        "the sensor's rated noise: a 5-sample residual sigma alone underestimates it "
        "(see interpretation.md, eq. 11); 0 gives the literal estimate.",
    ),
    UnstatedParameter(
        "d_P",
        "estimator.perception_range_m",
        "m",
        "perception range: beyond it dbar = d_P (eq. 7). It must exceed d_R + d_O at the "
        "fastest approach (Remark 5).",
    ),
    UnstatedParameter(
        "v_h (stale)",
        "estimator.unseen_human_speed_m_per_s",
        "m/s",
        "past `estimator.max_sample_age_s` (3 T_s) an estimate reads its last distance less "
        "(v_h + the robot's approach speed) x its age, down to 0: ISO 13855's hand speed "
        '(interpretation.md, "A stale estimate"); null reads it as adjacent at once.',
    ),
    UnstatedParameter(
        "eq. (11) mode",
        "estimator.mode",
        "",
        "line fit over the window (mean and closing speed); `mean` is the literal reading.",
    ),
    UnstatedParameter(
        "dbar_O",
        "obstacle.bubble.nominal_bubble_m",
        "m",
        "minimum obstacle bubble of eq. (10): 5 cm for a rigid box.",
    ),
    UnstatedParameter(
        "v_ref",
        "obstacle.bubble.speed_reference_m_per_s",
        "m/s",
        "K_v = 1 + v / v_ref: the bubble doubles at 1 m/s closing speed.",
    ),
    UnstatedParameter(
        "T_ref",
        "obstacle.bubble.sample_period_reference_s",
        "s",
        "K_t = 1 + T_s / T_ref: a 10 Hz sensor doubles the bubble.",
    ),
    UnstatedParameter(
        "K_a",
        "obstacle.bubble.frontal_impact_gain",
        "",
        "angle gain at a frontal impact; 1 because the 1-DOF scene has only frontal impacts.",
    ),
    UnstatedParameter(
        "m_O",
        "obstacle.mass_kg",
        "kg",
        "the obstacle follows its path through a stiff PD, so its mass barely matters; it "
        "does not enter eq. (10) unless `obstacle.bubble.obstacle_mass_kg` is set.",
    ),
    UnstatedParameter(
        "k_M",
        "msea.free_motion_stiffness_N_per_m",
        "N/m",
        "Stage I stiffness: the paper asks 0 < k_0 < k_M (eq. 20) but gives no value. "
        "4 k_0 doubles the free-motion bandwidth; much of MSEA's better tracking comes "
        "from it (table below).",
    ),
    UnstatedParameter(
        "k_0 (MSEA)",
        "msea.contact_stiffness_N_per_m",
        "N/m",
        "Stage III stiffness, the paper's k_0 (the same for all controllers).",
    ),
    UnstatedParameter(
        "k (SEA)",
        "sea.stiffness_N_per_m",
        "N/m",
        "SEA's nominal stiffness: the paper's k_0.",
    ),
    UnstatedParameter(
        "b_sat",
        "msea.damping_saturation_N_s_per_m",
        "N s/m",
        "Remark 7's tanh saturation of eq. (18); below m_R / T_R = 1000 N s/m, above "
        "which a damping held for one period would overshoot.",
    ),
    UnstatedParameter(
        "eps",
        "msea.min_tank_energy_J",
        "J",
        "tank floor of eq. (23), small next to H(0) = 12.5 J.",
    ),
    UnstatedParameter(
        "H_max",
        "msea.max_tank_energy_J",
        "J",
        "tank capacity (finite, >= H(0)); none means H(0) = 12.5 J, so the tank never stores "
        "more than it started with. The level stays within [0, H_max] for any input.",
    ),
    UnstatedParameter(
        "d_delta",
        "msea.switching.distance_margin_m",
        "m",
        "Remark 8 distance dead-zone: II -> I only once d >= d_delta.",
    ),
    UnstatedParameter(
        "F_delta",
        "msea.switching.force_margin_N",
        "N",
        "Remark 8 force dead-zone: III when |F_I| >= F_delta, released below F_delta / 2.",
    ),
    UnstatedParameter(
        "dwell",
        "msea.switching.min_dwell_s",
        "s",
        "no switch towards a less conservative stage within this time of the last one.",
    ),
    UnstatedParameter(
        "repeat hold",
        "msea.switching.repeat_hold_s",
        "s",
        "a second or later II -> I return within one approach waits this long in Stage II "
        "(one I -> II -> I cycle per hold: a flickering sensor cannot chatter, a hovering "
        "hand does not hold the robot in Stage II).",
    ),
    UnstatedParameter(
        "min braking time",
        "msea.min_braking_time_s",
        "s",
        "the eq. (17) stiffness ramp lasts at least this long, so k never jumps.",
    ),
    UnstatedParameter(
        "stiffness blend",
        "msea.stiffness_blend_time_s",
        "s",
        "after a switch the stiffness rises to the new nominal value linearly over this "
        "time (no force step, Remark 8's smooth transition).",
    ),
    UnstatedParameter(
        "eq. (15) plan",
        "msea.braking_plan_mode",
        "",
        "`exact` work and distance balance; `literal` is eq. (15).",
    ),
    UnstatedParameter(
        "eq. (17) target",
        "msea.stiffness_ramp_target",
        "",
        "`handover` (the default): ramp to the stiffness Stage III will apply; "
        "`handover_closing`: the same while closing in, k_0 while moving away (an obstacle "
        "that retreats after contact, as here); `contact_stiffness` is literal eq. (17) "
        "(ramp to k_0).",
    ),
    UnstatedParameter(
        "Stage I proximity range",
        "msea.proximity_energy_range_m",
        "m",
        "0: eq. (12) as printed. > 0: Remark 5's exteroception-adjusted E_max, falling "
        "linearly to E_SAFE as dbar closes within this range while the spring pulls toward "
        "the obstacle (the arm scenarios use 0.25-0.3 m; docs/interpretation.md).",
    ),
    UnstatedParameter(
        "Stage III push response",
        "msea.push_response",
        "",
        "`paper`: eqs. (19)-(21) as printed; `yield`: the robot yields to an obstacle that "
        "pushes (ratchet, bounded push, routing; docs/interpretation.md).",
    ),
    UnstatedParameter(
        "push memory",
        "msea.push_memory_s",
        "s",
        "with `yield`, a Stage III stay that begins this soon after the last keeps its "
        "yield offset (the contact force flickers during a push).",
    ),
    UnstatedParameter(
        "T_r (SSM)",
        "ssm.reaction_time_s",
        "s",
        "reaction time of the SSM baseline's S_p (ISO/TS 15066 eq. 1): the 20 ms sensor "
        "period plus the estimator window, controller and stop latency.",
    ),
    UnstatedParameter(
        "a (SSM)",
        "ssm.deceleration_m_per_s2",
        "m/s^2",
        "the braking deceleration S_p assumes and the protective stop applies: a tenth of "
        "a_m, a conservative guarantee.",
    ),
    UnstatedParameter(
        "C (SSM)",
        "ssm.intrusion_distance_m",
        "m",
        "intrusion distance of S_p: 0, the range is measured to the obstacle's surface.",
    ),
    UnstatedParameter(
        "Z_d (SSM)",
        "ssm.sensor_uncertainty_m",
        "m",
        "sensor position uncertainty of S_p: 3 sigma of the 5 mm range noise.",
    ),
    UnstatedParameter(
        "Z_r (SSM)",
        "ssm.robot_uncertainty_m",
        "m",
        "robot position uncertainty of S_p: 0, the slider's position is exact.",
    ),
    UnstatedParameter(
        "v_max (SSM)",
        "ssm.max_speed_m_per_s",
        "m/s",
        "speed limit of the governed reference x_G: above the reference's 2 m/s, so only "
        "S_p limits it.",
    ),
    UnstatedParameter(
        "T (SSM)",
        "ssm.control_period_s",
        "s",
        "the governor's tick: must equal T_R.",
    ),
    UnstatedParameter(
        "k_0 (SSM)",
        "ssm.stiffness_N_per_m",
        "N/m",
        "nominal impedance under the governor: IC's k_0, so SSM is IC away from the obstacle.",
    ),
    UnstatedParameter(
        "b_0 (SSM)",
        "ssm.damping_N_s_per_m",
        "N s/m",
        "IC's b_0.",
    ),
    UnstatedParameter(
        "contact dissipation",
        "contact.dissipation_s_per_m",
        "s/m",
        "Hunt-Crossley dissipation, just enough for Drake's contact solver.",
    ),
)


def scenario_value(scenario, key: str):
    """The value at a dotted scenario path, e.g. ``"msea.max_energy_J"``."""
    value = scenario
    for name in key.split("."):
        value = getattr(value, name)
    return value


def _value_text(value) -> str:
    if value is None:
        return "none"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def parameters_table_markdown(scenario) -> str:
    """The table of unstated parameters with their values in ``scenario``."""
    lines = ["| symbol | scenario key | value | why |", "|---|---|---|---|"]
    for item in UNSTATED_PARAMETERS:
        value = _value_text(scenario_value(scenario, item.key))
        unit = f" {item.unit}" if item.unit and value != "none" else ""
        lines.append(f"| {item.symbol} | `{item.key}` | {value}{unit} | {item.reason} |")
    return "\n".join(lines)


def paper_parameters_table_markdown(scenario) -> str:
    """The Section V values the paper states, beside the scenario's values."""
    lines = ["| symbol | scenario key | paper | scenario |", "|---|---|---|---|"]
    for symbol, key, unit, paper_value in PAPER_PARAMETERS:
        unit_text = f" {unit}" if unit else ""
        value = _value_text(scenario_value(scenario, key))
        lines.append(f"| {symbol} | `{key}` | {paper_value:g}{unit_text} | {value}{unit_text} |")
    return "\n".join(lines)


def iso_regions_table_markdown() -> str:
    """The ISO/TS 15066 body-region table (``msea_drake.core.iso15066``), one row per region."""
    from msea_drake.core.iso15066 import BODY_REGION_TABLE, BODY_REGIONS

    lines = [
        "| body region | ISO/TS 15066 region | k [N/mm] | m_H [kg] | F quasi-static [N] "
        "| F_T transient [N] | E limit [J] | F_T^2 / (2k) [J] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in BODY_REGION_TABLE:
        region = BODY_REGIONS.get(row.name)
        if region is None:
            limits = "- | - | - | -"
        else:
            derived = "" if row.energy_limit_J is not None else " (derived)"
            limits = (
                f"{region.quasi_static_force_N:g} | {region.transient_force_N:g} | "
                f"{region.energy_limit_J:.2f}{derived} | {region.safe_energy_J:.2f}"
            )
        lines.append(
            f"| `{row.name}` | {row.iso_name.replace('_', ' / ')} | {row.stiffness_N_per_mm:g} | "
            f"{row.effective_mass_kg:g} | {limits} |"
        )
    return "\n".join(lines)
