"""Closed loop with a faulty range sensor: faults fall to the safe side.

Dropped samples are ignored by the estimator; once the newest sample is
older than ``max_sample_age_s`` (3 T_s) the metric assumes the obstacle is
adjacent (d < 0: collision expected). A flaky sensor therefore costs
tracking, never safety, and a dead one keeps the robot in Stage II.
"""

import itertools

import numpy as np
import pytest

from msea_drake.diagrams.one_dof import build_one_dof_diagram, simulate
from msea_drake.metrics import run_metrics

PERIOD_S = 1e-3


def _run(scenario, dropout_probability, controller="MSEA"):
    scenario = scenario.with_values({"sensor.dropout_probability": dropout_probability})
    log = simulate(build_one_dof_diagram(scenario, controller))
    return log, run_metrics(log, PERIOD_S)


@pytest.fixture(scope="module")
def ic_peak_force_N(paper_result):
    return paper_result[1].summary["controllers"]["IC"]["peak_interaction_force_N"]


def test_flaky_sensor_keeps_the_safety_claims(paper_scenario, ic_peak_force_N):
    """30 % of the samples lost: contacts stay soft and the state finite."""
    _, metrics = _run(paper_scenario, 0.3)
    assert metrics["all_finite"]
    assert metrics["peak_interaction_force_N"] <= 0.5 * ic_peak_force_N
    assert metrics["max_energy_stage3_J"] <= 1.05 * paper_scenario.msea.safe_energy_J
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
    """Almost every sample lost: collision expected for the whole run."""
    log, metrics = _run(paper_scenario, 0.999)
    assert metrics["all_finite"]
    stage_time = metrics["stage_time_s"]
    assert stage_time["II"] >= 0.99 * metrics["sim_time_s"]
    # Stage II ramps k down to the Stage III hand-over stiffness: the robot
    # is soft and slow and never pushes the obstacle hard.
    assert metrics["peak_interaction_force_N"] <= 2.0
    assert np.max(np.abs(log.robot_velocity_m_per_s)) < 2.0
