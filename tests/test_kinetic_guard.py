"""Stage III's kinetic guard (msea_drake.core.kinetic_guard) and its arm runs.

The bound it rests on (1/2 m_w (w . v_P)^2 <= 1/2 qdot^T M qdot for every
point and direction), its rate law, its checks, and two measured cases: the
depth camera's worst Stage III energy found by the falsification search
(1.317 E_SAFE as found, 1.135 with the contact speed limit alone) and the
Kinova's seed 3 (1.100 E_SAFE), both back at E_SAFE with the guard.
"""

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_depth_camera import require_egl

from msea_drake.core.kinetic_guard import KineticGuardParams, guard_rate_per_s, kinetic_energy_J
from msea_drake.robot_tables import run_summary
from msea_drake.scenes.arm.scenario import load_arm_scenario

FALSIFY_FILES = Path(__file__).resolve().parents[1] / "docs" / "falsify"

PERIOD_S = 1e-3


def _spd(rng, n):
    a = rng.normal(size=(n, n))
    return a @ a.T + 0.05 * np.eye(n)


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 9))
def test_the_kinetic_energy_along_any_axis_at_any_point_is_at_most_the_arms(seed, n):
    """Cauchy-Schwarz in the metric M: the module's bound, on random arms."""
    rng = np.random.default_rng(seed)
    mass_matrix = _spd(rng, n)
    velocity = rng.normal(size=n)
    jacobian = rng.normal(size=(3, n))  # a point's translational Jacobian
    w = rng.normal(size=3)
    w /= np.linalg.norm(w)
    mobility = float(w @ jacobian @ np.linalg.solve(mass_matrix, jacobian.T) @ w)
    along_J = 0.5 * float(w @ jacobian @ velocity) ** 2 / mobility
    assert along_J <= kinetic_energy_J(mass_matrix, velocity) * (1.0 + 1e-9) + 1e-12


def test_the_rate_is_zero_at_or_below_the_limit_and_ln_above():
    assert guard_rate_per_s(0.1, 0.2, 0.01, PERIOD_S) == 0.0
    assert guard_rate_per_s(0.2, 0.2, 0.01, PERIOD_S) == 0.0
    # T = e^2 E: beta = ln(e^2) / (2 t_r) = 1 / t_r.
    assert guard_rate_per_s(0.2 * math.e**2, 0.2, 0.01, PERIOD_S) == pytest.approx(100.0)
    # At most 1 / (2 T_R), and that for a T that is not finite.
    assert guard_rate_per_s(1e9, 0.2, 0.01, PERIOD_S) == 500.0
    assert guard_rate_per_s(math.nan, 0.2, 0.01, PERIOD_S) == 500.0
    assert guard_rate_per_s(math.inf, 0.2, 0.01, PERIOD_S) == 500.0


@pytest.mark.parametrize("start_over_limit", [1.5, 6.0, 100.0])
def test_the_guard_takes_the_kinetic_energy_down_to_the_limit_with_its_time_constant(
    start_over_limit,
):
    """tau = -beta M qdot gives qdot' = qdot (1 - beta T_R) per tick, so
    ln(T / E_SAFE) decays with the time constant t_r: from 100 E_SAFE to
    1.03 E_SAFE in 5 t_r, monotonically, and never below the limit."""
    rng = np.random.default_rng(3)
    mass_matrix = _spd(rng, 7)
    limit_J, response_s = 0.2, 0.01
    velocity = rng.normal(size=7)
    velocity *= math.sqrt(start_over_limit * limit_J / kinetic_energy_J(mass_matrix, velocity))
    energies = []
    for _ in range(round(5 * response_s / PERIOD_S)):
        rate = guard_rate_per_s(
            kinetic_energy_J(mass_matrix, velocity), limit_J, response_s, PERIOD_S
        )
        velocity = velocity * (1.0 - rate * PERIOD_S)
        energies.append(kinetic_energy_J(mass_matrix, velocity))
    assert all(b <= a + 1e-15 for a, b in itertools.pairwise(energies))
    assert energies[-1] <= 1.05 * limit_J
    assert min(energies) >= 0.95 * limit_J


def test_bad_parameters_are_refused_by_name():
    with pytest.raises(ValueError, match="response_time_s"):
        KineticGuardParams(response_time_s=0.0)
    with pytest.raises(ValueError, match="response_time_s"):
        KineticGuardParams(response_time_s=math.nan)
    with pytest.raises(ValueError, match="enabled"):
        KineticGuardParams(enabled="yes")


def _msea_summary(scenario) -> dict:
    return run_summary(scenario, ("MSEA",))


@pytest.mark.slow
@pytest.mark.parametrize("guarded", [False, True])
def test_the_guard_holds_the_robots_share_when_the_critical_part_changes_under_a_push(guarded):
    """The push search's trial 43: under the push the critical part changes
    from the hand to the forearm, and the arm, pushed, carries 0.44 J along
    the new axis. Without the guard the robot's share of E_III is 4.2
    E_SAFE (4.3 as found, before the contact speed limit); with it the arm's
    kinetic energy is damped to E_SAFE and the share is 0.05 E_SAFE."""
    scenario = load_arm_scenario(FALSIFY_FILES / "push_robot_stage3_energy_over_safe.yaml")
    scenario = scenario.with_values(
        {"msea.contact_speed_limit_m_per_s": 0.2, "task.kinetic_guard.enabled": guarded}
    )
    summary = _msea_summary(scenario)
    msea = summary["controllers"]["MSEA"]
    share = summary["claims"]["msea_robot_energy_stage3_over_safe"]
    if guarded:
        assert msea["kinetic_guard_time_s"] > 0.0
        assert share <= 1.05
    else:
        assert msea["kinetic_guard_time_s"] == 0.0
        assert share > 3.0


@pytest.mark.slow
def test_the_guard_holds_e_safe_through_the_cameras_axis_turn():
    """The depth camera's worst Stage III energy found by the search (trial
    24): the axis turns by 40 degrees while the arm presses the hand. 1.317
    E_SAFE as found, 1.135 with the contact speed limit alone (measured);
    with the guard too, E_SAFE (about 1.2 min of rendering)."""
    require_egl()
    scenario = load_arm_scenario(FALSIFY_FILES / "camera_defaults_stage3_energy_over_safe.yaml")
    scenario = scenario.with_values(
        {"msea.contact_speed_limit_m_per_s": 0.2, "task.kinetic_guard.enabled": True}
    )
    msea = _msea_summary(scenario)["controllers"]["MSEA"]
    assert msea["kinetic_guard_time_s"] > 0.0
    assert msea["max_energy_stage3_J"] <= 1.05 * scenario.msea.safe_energy_J


def test_a_guard_without_its_energy_limit_is_refused_by_name():
    from pydrake.math import RigidTransform

    from msea_drake.scenes.arm.control_plant import make_arm_control_plant
    from msea_drake.systems.arm_task_controller import ArmTaskController

    control = make_arm_control_plant()
    gains = dict(
        control_period_s=1e-3,
        stiffness_N_per_m=1000.0,
        damping_N_s_per_m=100.0,
        rotational_stiffness_N_m_per_rad=60.0,
        rotational_damping_N_m_s_per_rad=4.0,
        posture_position_rad=np.zeros(control.plant.num_positions()),
        posture_stiffness_N_m_per_rad=5.0,
        posture_damping_N_m_s_per_rad=2.0,
    )
    geometries = (("panda_link7", RigidTransform()),)
    with pytest.raises(ValueError, match="kinetic_energy_limit_J"):
        ArmTaskController(
            control, geometries, 1, kinetic_guard=KineticGuardParams(enabled=True), **gains
        )
    # Disabled, it needs none; enabled with E_SAFE, it builds.
    ArmTaskController(
        control, geometries, 1, kinetic_guard=KineticGuardParams(enabled=False), **gains
    )
    ArmTaskController(
        control,
        geometries,
        1,
        kinetic_guard=KineticGuardParams(enabled=True),
        kinetic_energy_limit_J=0.2,
        **gains,
    )
