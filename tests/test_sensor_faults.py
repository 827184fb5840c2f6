"""Closed loop with a faulty range sensor: faults fall to the safe side.

Dropped samples are ignored by the estimator; once the newest sample is
older than ``max_sample_age_s`` (3 T_s) the metric assumes the obstacle is
adjacent (d < 0: collision expected). A flaky sensor therefore costs
tracking, never safety, and a dead one keeps the robot in Stage II.
"""

import itertools

import numpy as np
import pytest
from test_paper_scenario import ENERGY_ROUNDING_J, stage3_energy_J

from msea_drake.metrics import run_metrics
from msea_drake.scenes.slider.diagram import build_slider_diagram, simulate

PERIOD_S = 1e-3


def _run(scenario, dropout_probability, controller="MSEA"):
    scenario = scenario.with_values({"sensor.dropout_probability": dropout_probability})
    log = simulate(build_slider_diagram(scenario, controller))
    return log, run_metrics(log, PERIOD_S)


@pytest.fixture(scope="module")
def ic_peak_force_N(paper_result):
    return paper_result[1].summary["controllers"]["IC"]["peak_interaction_force_N"]


def test_flaky_sensor_keeps_the_safety_claims(paper_scenario, ic_peak_force_N):
    """30 % of the samples lost: contacts stay soft and the state finite."""
    log, metrics = _run(paper_scenario, 0.3)
    assert metrics["all_finite"]
    assert metrics["peak_interaction_force_N"] <= 0.5 * ic_peak_force_N
    # E_tot recomputed from the log (measured max: E_SAFE to rounding).
    energy = stage3_energy_J(log, paper_scenario.robot.mass_kg)
    assert energy.size > 500  # measured: 703 Stage III samples
    assert energy.max() <= paper_scenario.msea.safe_energy_J + ENERGY_ROUNDING_J
    assert metrics["min_tank_energy_J"] >= paper_scenario.msea.min_tank_energy_J
    # Stale data sends the FSM to Stage II more often than the two approaches
    # need, but every return to Stage I waits the dwell time (Remark 8).
    stages = metrics["stage_intervals"]
    assert metrics["stage_switches"] > 8
    for previous, current in itertools.pairwise(stages):
        if current["stage"] == "I":
            duration_s = previous["end_s"] - previous["start_s"]
            assert duration_s >= paper_scenario.msea.switching.min_dwell_s - PERIOD_S


def test_dead_sensor_keeps_the_robot_in_stage_two(paper_scenario):
    """Almost every sample lost: collision expected for the whole run.

    Stage II does not stop the robot from tracking (measured: up to 1.98 m/s
    of the reference's 2 m/s), but on this scenario the robot never reaches
    the obstacle: no contact at all.
    """
    log, metrics = _run(paper_scenario, 0.999)
    assert metrics["all_finite"]
    stage_time = metrics["stage_time_s"]
    assert stage_time["II"] >= 0.99 * metrics["sim_time_s"]
    assert metrics["contact_intervals_s"] == []
    assert np.all(log.interaction_force_N == 0.0)


def test_dead_sensor_with_a_real_contact_and_a_slow_reference(paper_scenario):
    """A dead sensor, a static obstacle at 0.4 m on the path of a slow
    reference (x_V = 0.5 sin t, 0.5 m/s): the robot meets it twice.

    The robot is never faster than its reference (measured 0.990 of its
    peak speed), the contact force stays below sqrt(2 E_SAFE k_m) = 14.1 N,
    the force of a contact spring holding all of E_SAFE (measured 5.0 N),
    and the Stage III energy below E_SAFE (measured 0.18 J).
    """
    scenario = paper_scenario.with_values(
        {
            "reference.amplitude_m": 0.5,
            "obstacle.path.offset_m": 0.4,
            "obstacle.path.amplitude_m": 0.0,
        }
    )
    log, metrics = _run(scenario, 0.999)
    assert metrics["all_finite"]
    assert len(metrics["contact_intervals_s"]) == 2
    assert metrics["stage_time_s"]["III"] > 1.0
    reference_speed = np.abs(np.gradient(log.reference_position_m, log.time_s))
    assert np.max(np.abs(log.robot_velocity_m_per_s)) < np.max(reference_speed)
    safe_energy_J = scenario.msea.safe_energy_J
    k_m = scenario.contact.stiffness_N_per_m
    assert 1.0 < metrics["peak_interaction_force_N"] <= np.sqrt(2.0 * safe_energy_J * k_m)
    energy = stage3_energy_J(log, scenario.robot.mass_kg)
    assert energy.max() <= safe_energy_J + ENERGY_ROUNDING_J


def test_readings_out_of_range_are_counted_in_the_summary(paper_scenario):
    """A sensor with 100 m of noise (issue 25): about half its readings lie
    below -d_P, out of any physical range. Each is counted in the run's
    ``input_faults`` (measured: 83 of the 151 samples of 3 s), none enters
    the estimate (its period holds the fail-safe one), so the robot spends
    most of the run in Stage II and never touches the obstacle.
    """
    scenario = paper_scenario.with_values({"sensor.noise_sigma_m": 100.0})
    log = simulate(build_slider_diagram(scenario, "MSEA"), duration_s=3.0)
    metrics = run_metrics(log, PERIOD_S)
    floor_m = -scenario.estimator.perception_range_m
    expected = int(np.count_nonzero(log.range_m < floor_m))
    assert expected > 50
    assert metrics["input_faults"] == {
        "range_samples": expected,
        "force_ticks": 0,
        "controller_ticks": 0,
    }
    assert metrics["all_finite"]
    assert metrics["stage_time_s"]["II"] > 0.5 * metrics["sim_time_s"]
    assert metrics["contact_intervals_s"] == []
