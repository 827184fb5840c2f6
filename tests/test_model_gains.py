"""The arm's task gains from its own model (msea_drake.core.discrete_gains,
msea_drake.scenes.arm.model_gains; docs/robots.md "Gains from the model").

- The caps, on a single inertia sampled at T_R: the capped damper removes
  a fixed share of the velocity per tick and never reverses it; the capped
  spring stays stable (Hypothesis over inertia and period).
- The effective inertias from M and J: known values on a diagonal arm, the
  null-space mobility makes no task motion, and a square Jacobian has none.
- The scenario: unset gains on the Panda are the nominal ones (no cap
  active, so arm.yaml runs as before the rules); a gain a file sets is kept;
  a UR10 given only by its model gets its rotational damping from its
  wrist's inertia; a negative gain is refused by key.
"""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from test_robots import require_robot_data

from msea_drake.config import ScenarioError
from msea_drake.core.discrete_gains import (
    DAMPING_TICK_RATIO,
    STIFFNESS_TICK_RATIO,
    cap_gain,
    effective_inertias,
    max_damping,
    max_stiffness,
)
from msea_drake.scenes.arm.control_plant import make_arm_control_plant
from msea_drake.scenes.arm.inverse_kinematics import tcp_inverse_kinematics
from msea_drake.scenes.arm.model_gains import NOMINAL_TASK_GAINS, effective_inertias_at
from msea_drake.scenes.arm.scenario import arm_scenario_from_yaml, load_arm_scenario

_inertias = st.floats(min_value=1e-6, max_value=1e3)
_periods = st.floats(min_value=1e-4, max_value=1e-2)


@given(_inertias, _periods)
def test_the_capped_damper_never_reverses_the_velocity_it_damps(inertia, period_s):
    damping = max_damping(inertia, period_s)
    # One tick of a zero-order-held damper on the inertia: v' = (1 - b T / m) v.
    factor = 1.0 - damping * period_s / inertia
    assert factor == pytest.approx(1.0 - DAMPING_TICK_RATIO)
    assert 0.0 < factor < 1.0


@given(_inertias, _periods)
def test_the_capped_spring_is_stable_when_sampled(inertia, period_s):
    stiffness = max_stiffness(inertia, period_s)
    assert math.sqrt(stiffness / inertia) * period_s == pytest.approx(STIFFNESS_TICK_RATIO)
    # Semi-implicit Euler of m x'' = -k x: [x; v] -> A [x; v]; |eig| <= 1.
    w2t2 = stiffness / inertia * period_s**2
    step = np.array([[1.0 - w2t2, period_s], [-stiffness / inertia * period_s, 1.0]])
    assert np.abs(np.linalg.eigvals(step)).max() <= 1.0 + 1e-9


def test_a_gain_is_the_nominal_value_or_the_cap_whichever_is_lower():
    low = cap_gain(4.0, 0.5e-3, 1e-3, "damping")
    assert low.value == pytest.approx(0.4) and low.capped
    high = cap_gain(4.0, 10e-3, 1e-3, "damping")
    assert high.value == 4.0 and not high.capped
    free = cap_gain(2.0, math.inf, 1e-3, "damping")
    assert free.value == 2.0 and free.cap == math.inf
    with pytest.raises(ValueError, match="kind"):
        cap_gain(1.0, 1.0, 1e-3, "spring")
    with pytest.raises(ValueError, match="inertia"):
        max_damping(0.0, 1e-3)
    with pytest.raises(ValueError, match="control_period_s"):
        max_stiffness(1.0, 0.0)


def test_the_inertias_of_a_diagonal_arm_are_its_lightest_directions():
    # Six joints, each moving one TCP coordinate: [omega; v] = q_dot.
    masses = np.array([0.2, 0.3, 0.4, 2.0, 3.0, 5.0])
    inertias = effective_inertias(np.diag(masses), np.eye(6))
    assert inertias.rotational_kg_m2 == pytest.approx(0.2)
    assert inertias.translational_kg == pytest.approx(2.0)
    assert inertias.posture_kg_m2 == math.inf  # a square Jacobian: no null space


def test_the_null_space_mobility_makes_no_task_motion():
    rng = np.random.default_rng(3)
    root = rng.normal(size=(7, 7))
    mass_matrix = root @ root.T + 7.0 * np.eye(7)
    jacobian = rng.normal(size=(6, 7))
    inertias = effective_inertias(mass_matrix, jacobian)
    assert 0.0 < inertias.posture_kg_m2 < math.inf
    # The lightest null-space motion: a torque N^T tau moves q by M^-1 N^T
    # tau, which the task Jacobian does not see.
    inverse = np.linalg.inv(mass_matrix)
    task_inertia = np.linalg.inv(jacobian @ inverse @ jacobian.T)
    null_mobility = inverse - inverse @ jacobian.T @ task_inertia @ jacobian @ inverse
    assert np.abs(jacobian @ null_mobility).max() < 1e-9
    largest = np.linalg.eigvalsh(null_mobility).max()
    assert inertias.posture_kg_m2 == pytest.approx(1.0 / largest)
    with pytest.raises(ValueError, match="positive definite"):
        effective_inertias(-mass_matrix, jacobian)
    with pytest.raises(ValueError, match="task_jacobian"):
        effective_inertias(mass_matrix, jacobian[:5])


def test_the_panda_runs_its_nominal_gains_since_no_cap_is_active():
    scenario = load_arm_scenario("arm")
    gains = scenario.task_gains()
    assert gains.given == ()
    assert not any(gain.capped for gain in gains.derived.values())
    task = scenario.controller_config().task
    for key, nominal in NOMINAL_TASK_GAINS.items():
        assert getattr(task, key) == nominal
    # The controller side gets numbers; the scenario keeps what the file said.
    assert scenario.task.rotational_damping_N_m_s_per_rad is None
    lines = "\n".join(gains.lines())
    assert "task.rotational_damping_N_m_s_per_rad = 4 (nominal" in lines


def test_a_gain_the_file_sets_is_applied_as_given():
    scenario = arm_scenario_from_yaml(
        "extends: arm.yaml\ntask: {rotational_damping_N_m_s_per_rad: 9.5}\n"
    )
    gains = scenario.task_gains()
    assert gains.given == ("rotational_damping_N_m_s_per_rad",)
    assert scenario.controller_config().task.rotational_damping_N_m_s_per_rad == 9.5
    rule = gains.rules["rotational_damping_N_m_s_per_rad"].value
    assert rule == 4.0  # the Panda's nominal, no cap: what the file replaced
    assert f"= 9.5 (set by the scenario; the model's rule gives {rule:.4g})" in "\n".join(
        gains.lines()
    )


def test_a_ur10_given_only_by_its_model_gets_its_wrists_damping():
    require_robot_data()
    scenario = arm_scenario_from_yaml(
        "extends: arm.yaml\n"
        "robot:\n"
        "  model: package://example-robot-data/robots/ur_description/urdf/ur10_robot.urdf\n"
        "  tcp_frame: tool0\n"
        "  base_position_m: [-0.25, 0.0, 0.0]\n"
        "  home_position_rad: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]\n"
    )
    gains = scenario.task_gains()
    damping = gains.derived["rotational_damping_N_m_s_per_rad"]
    assert damping.capped
    period_s = scenario.robot.control_period_s
    # The cap of the wrist about its own axis, which is below arm.yaml's 4 N m
    # s/rad (docs/arms_judged.md: 7.6 x the tick's share at 4).
    assert damping.value == pytest.approx(
        DAMPING_TICK_RATIO * gains.inertias.rotational_kg_m2 / period_s
    )
    assert 0.2 < damping.value < 1.0
    # Its q(0) inertia is no lighter than the smallest along the task.
    control = make_arm_control_plant(scenario.robot)
    reference = scenario.reference
    start = tcp_inverse_kinematics(
        control, reference.position_m(0.0), reference.orientation_rpy_rad
    )
    at_start = effective_inertias_at(control, start, period_s)
    assert at_start.rotational_kg_m2 >= gains.inertias.rotational_kg_m2
    # Six joints, a six-row task: the posture terms act on nothing.
    assert gains.inertias.posture_kg_m2 == math.inf


@pytest.mark.parametrize(
    "key",
    ["damping_N_s_per_m", "rotational_damping_N_m_s_per_rad", "posture_damping_N_m_s_per_rad"],
)
def test_a_negative_gain_is_refused_by_its_key(key):
    with pytest.raises(ScenarioError, match=f"task.{key}"):
        arm_scenario_from_yaml(f"extends: arm.yaml\ntask: {{{key}: -1.0}}\n")


def test_the_docs_gains_table_is_current():
    require_robot_data()
    from pathlib import Path

    from msea_drake import robot_tables

    docs = Path(__file__).resolve().parents[1] / "docs" / "robots.md"
    assert robot_tables.main(["--gains", "--check", "--docs", str(docs)]) == 0
