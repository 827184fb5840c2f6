"""Closed-loop invariants (msea_drake.invariants) on seeded randomized scenarios."""

import dataclasses
import math
import types

import numpy as np
import pytest

from msea_drake.invariants import Violation, check_pair, check_run
from msea_drake.metrics import run_metrics
from msea_drake.scenes.slider.diagram import build_slider_diagram, simulate
from msea_drake.scenes.slider.scenario import load_scenario

PERIOD_S = 1e-3

# The values of issue 8 that took the tank below its floor with a chattering
# Stage III force before the gate bounded the worst-case draw.
SMALL_TANK = {
    "msea.initial_tank_state": 0.7,
    "msea.min_tank_energy_J": 0.05,
    "msea.safe_energy_J": 2.0,
    "msea.safe_power_W": 2.0,
}


def _random_changes(rng: np.random.Generator) -> dict:
    """One randomized 1-DOF scenario around Section V (valid by construction)."""
    max_energy_J = float(rng.uniform(3.0, 20.0))
    return {
        "seed": int(rng.integers(0, 1000)),
        "msea.max_energy_J": max_energy_J,
        "msea.safe_energy_J": float(rng.uniform(0.2, 0.6) * max_energy_J / 3.0),
        "msea.safe_power_W": float(rng.uniform(0.2, 5.0)),
        "msea.initial_tank_state": float(rng.uniform(0.5, 5.0)),
        "msea.min_tank_energy_J": float(rng.uniform(0.02, 0.1)),
        "msea.free_motion_stiffness_N_per_m": float(rng.uniform(100.0, 600.0)),
        "obstacle.path.offset_m": float(rng.uniform(2.2, 2.8)),
        "obstacle.path.amplitude_m": float(rng.uniform(-1.2, -0.3)),
        "obstacle.path.angular_frequency_rad_per_s": float(rng.uniform(0.7, 1.8)),
        "contact.stiffness_N_per_m": float(rng.uniform(50.0, 400.0)),
        "sensor.noise_sigma_m": float(rng.uniform(0.0, 0.01)),
    }


RANDOM_SCENARIOS = [_random_changes(np.random.default_rng(1000 + k)) for k in range(10)]


@pytest.fixture(scope="module")
def base():
    return load_scenario()


def _run(scenario, controller):
    log = simulate(build_slider_diagram(scenario, controller))
    return log, run_metrics(log, PERIOD_S)


@pytest.mark.slow
@pytest.mark.parametrize("index", range(len(RANDOM_SCENARIOS)))
def test_randomized_scenarios_keep_every_invariant(index, base):
    # 3.5 s covers the first approach, contact and release of every draw.
    scenario = base.with_values({**RANDOM_SCENARIOS[index], "duration_s": 3.5})
    msea_log, msea = _run(scenario, "MSEA")
    ic_log, ic = _run(scenario, "IC")
    violations = check_run(scenario, msea_log) + check_run(scenario, ic_log)
    assert violations == [], [v.message for v in violations]
    # Tolerance: with a slow obstacle the contact force is set by the
    # obstacle pushing a damped robot and MSEA can exceed IC by ~0.1 %
    # (docs/reliability.md); 2 % still catches a controller that pushes.
    assert check_pair(msea, ic, rel_tol=0.02) == []


@pytest.mark.slow
def test_small_tank_stays_above_its_floor_without_chatter(base):
    """Issue 8: H fell to 0.044 J < eps = 0.05 J and F_C flipped 0 <-> 17 N."""
    scenario = base.with_values(SMALL_TANK)
    log, metrics = _run(scenario, "MSEA")
    assert check_run(scenario, log) == []
    assert metrics["min_tank_energy_J"] >= 0.05
    # The floor is really reached (the gate is exercised, not avoided).
    assert metrics["min_tank_energy_J"] <= 0.05 * 1.01
    steps = np.abs(np.diff(log.telemetry["force_N"]))
    # Before the fix 198 steps over 5 N; now one where the velocity passes
    # -a_m T_R (the worst-case draw changes sign) per contact, plus the
    # Stage III -> II exits: 6 on this run.
    assert np.count_nonzero(steps > 5.0) <= 10


@pytest.mark.slow
@pytest.mark.parametrize(
    "changes",
    [
        {"sensor.dropout_probability": 0.6},
        {**RANDOM_SCENARIOS[9], "duration_s": 3.5},
    ],
    ids=["dropout_0.6", "random_9"],
)
def test_repeat_hold_in_closed_loop(changes, base):
    scenario = base.with_values(changes)
    log, _ = _run(scenario, "MSEA")
    assert [v.name for v in check_run(scenario, log)] == []


# Synthetic logs: every check must be able to fail.


def _log(n=200, **changes):
    time_s = np.arange(n) * PERIOD_S
    zeros = np.zeros(n)
    telemetry = {
        "tick_time_s": time_s,
        "force_N": zeros.copy(),
        "stiffness_N_per_m": zeros.copy(),
        "damping_N_s_per_m": zeros.copy(),
        "total_energy_J": zeros.copy(),
        "power_W": zeros.copy(),
        "tank_energy_J": np.full(n, 12.5),
        "applied_stage": np.ones(n),
    }
    log = types.SimpleNamespace(
        time_s=time_s,
        robot_position_m=zeros.copy(),
        robot_velocity_m_per_s=zeros.copy(),
        interaction_force_N=zeros.copy(),
        telemetry=telemetry,
        metric={"perceived_distance_m": np.full(n, 1.0), "safety_metric_m": np.ones(n)},
    )
    for key, value in changes.items():
        section, _, name = key.partition(".")
        if name:
            getattr(log, section)[name][:] = value
        else:
            getattr(log, section)[:] = value
    return log


def _names(scenario, log):
    return [violation.name for violation in check_run(scenario, log)]


def test_a_clean_synthetic_log_has_no_violation(base):
    assert check_run(base, _log()) == []


def test_each_invariant_can_fail(base):
    log = _log()
    log.robot_position_m[50] = math.nan
    assert _names(base, log) == ["finite"]
    log = _log()
    log.telemetry["force_N"][10] = 100.5
    assert _names(base, log) == ["control_force"]
    log = _log()
    log.telemetry["tank_energy_J"][20:] = 0.09
    violation = check_run(base, log)[0]
    assert violation == Violation("tank_floor", 0.02, 0.09, 0.1, "H = 0.09 J < eps = 0.1 J") or (
        violation.name,
        violation.value,
    ) == ("tank_floor", 0.09)
    log = _log()
    log.telemetry["applied_stage"][100:] = 3
    log.telemetry["total_energy_J"][150] = 1.2
    assert _names(base, log) == ["stage3_energy"]
    # Where the kinetic energy alone exceeds E_SAFE the controller cannot act.
    log.robot_velocity_m_per_s[150] = 1.5
    assert _names(base, log) == []


def test_dwell_allows_only_safer_switches_within_it(base):
    log = _log()
    log.telemetry["applied_stage"][100:120] = 2  # I -> II -> I within 20 ms
    assert _names(base, log) == ["dwell"]
    log = _log()
    log.telemetry["applied_stage"][100:] = 2
    log.telemetry["applied_stage"][110:] = 3  # II -> III after 10 ms: allowed
    assert _names(base, log) == []


def test_a_second_cycle_before_the_repeat_hold_is_a_violation(base):
    log = _log(600)
    log.telemetry["applied_stage"][100:200] = 2
    log.telemetry["applied_stage"][300:400] = 2  # back to I after 0.1 s of II
    assert _names(base, log) == ["repeat_hold"]
    log.metric["perceived_distance_m"][250] = base.estimator.perception_range_m  # clear
    assert _names(base, log) == []


def test_a_second_cycle_after_the_repeat_hold_is_allowed(base):
    hold_ticks = round(base.msea.switching.repeat_hold_s / PERIOD_S)
    log = _log(400 + hold_ticks)
    log.telemetry["applied_stage"][100:200] = 2
    log.telemetry["applied_stage"][300 : 300 + hold_ticks] = 2
    assert _names(base, log) == []
    log.telemetry["applied_stage"][300 + hold_ticks - 2] = 1  # two ticks short
    log.telemetry["applied_stage"][300 + hold_ticks - 1] = 1
    assert "repeat_hold" in _names(base, log)


def test_check_pair():
    assert check_pair({"peak_interaction_force_N": 9.7}, {"peak_interaction_force_N": 24.8}) == []
    (violation,) = check_pair(
        {"peak_interaction_force_N": 15.015}, {"peak_interaction_force_N": 15.001}
    )
    assert violation.name == "peak_force_vs_ic" and math.isnan(violation.time_s)
    assert (
        check_pair(
            {"peak_interaction_force_N": 15.015}, {"peak_interaction_force_N": 15.001}, rel_tol=0.01
        )
        == []
    )
    assert dataclasses.is_dataclass(violation)
    with pytest.raises(dataclasses.FrozenInstanceError):
        violation.name = "x"
