"""Stage I's exteroception-adjusted energy limit (Remark 5, ``proximity_energy_range_m``)."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from msea_drake.core.controllers import ControllerInput, MseaController, Stage
from msea_drake.core.params import MseaParams, RobotLimits

ROBOT = RobotLimits(mass_kg=3.0, max_force_N=1e4, max_jerk_m_per_s3=6500.0)
E_MAX, E_SAFE, RANGE = 10.0, 0.2, 0.3


def controller(range_m: float = RANGE) -> MseaController:
    params = MseaParams(
        free_motion_stiffness_N_per_m=6000.0,
        contact_stiffness_N_per_m=1000.0,
        max_energy_J=E_MAX,
        safe_energy_J=E_SAFE,
        proximity_energy_range_m=range_m,
        stiffness_blend_time_s=0.0,
    )
    return MseaController(ROBOT, params)


def test_zero_range_is_the_papers_constant_e_max():
    law = controller(0.0)
    for separation in (0.0, 0.01, 0.3, math.inf, math.nan):
        assert law.free_motion_energy_limit_J(separation, 0.1) == E_MAX


@pytest.mark.parametrize(
    ("separation_m", "expected_J"),
    [
        (0.0, E_SAFE),
        (0.075, E_SAFE + 0.25 * (E_MAX - E_SAFE)),
        (0.15, E_SAFE + 0.5 * (E_MAX - E_SAFE)),
        (0.3, E_MAX),
        (2.0, E_MAX),
        (math.inf, E_MAX),
        (-0.01, E_SAFE),  # in penetration
        (math.nan, E_SAFE),  # unknown: the safe side
    ],
)
def test_the_limit_falls_linearly_to_e_safe_toward_the_obstacle(separation_m, expected_J):
    assert controller().free_motion_energy_limit_J(separation_m, 0.05) == pytest.approx(
        expected_J, abs=1e-12
    )


def test_a_spring_that_pulls_away_from_the_obstacle_keeps_e_max():
    """x_V - x < 0 along u: the spring brakes the approach, its energy is no threat."""
    assert controller().free_motion_energy_limit_J(0.01, -0.05) == E_MAX


@given(
    separation_m=st.floats(0.0, 1.0),
    error_m=st.floats(0.0, 0.5),
    velocity=st.floats(-0.3, 0.3),
)
def test_stage1_never_stores_more_than_the_limit_toward_a_near_obstacle(
    separation_m, error_m, velocity
):
    """E_tot of the commanded (k, error, v) stays within E_I whenever the kinetic part does."""
    law = controller()
    state = law.initial_state()
    inputs = ControllerInput(
        time_s=1.0,
        position_m=0.0,
        velocity_m_per_s=velocity,
        reference_position_m=error_m,
        effective_mass_kg=ROBOT.mass_kg,
        max_force_N=ROBOT.max_force_N,
        stage=int(Stage.FREE_MOTION),
        available_distance_m=separation_m,
        separation_distance_m=separation_m,
    )
    _, output = law.step(state, inputs)
    limit = law.free_motion_energy_limit_J(separation_m, error_m)
    kinetic = 0.5 * ROBOT.mass_kg * velocity**2
    if kinetic <= limit:
        assert output.total_energy_J <= limit + 1e-9
    # Never stiffer than k_M, and the limit only ever lowers it.
    assert 0.0 <= output.stiffness_N_per_m <= 6000.0


def test_near_the_obstacle_the_spring_is_softer_than_far_away():
    law = controller()

    def stiffness(separation_m):
        inputs = ControllerInput(
            1.0, 0.0, 0.0, 0.05, 3.0, 1e4, int(Stage.FREE_MOTION), separation_m, separation_m
        )
        return law.step(law.initial_state(), inputs)[1].stiffness_N_per_m

    # 1/2 k 0.05^2 <= E_I: k_M = 6000 N/m stores 7.5 J, allowed only far away.
    assert stiffness(1.0) == pytest.approx(6000.0)
    assert stiffness(0.02) == pytest.approx(
        2.0 * (E_SAFE + (E_MAX - E_SAFE) * 0.02 / RANGE) / 0.05**2
    )


@pytest.mark.parametrize("value", [-0.1, math.nan, math.inf, 1e3])
def test_the_range_is_validated_by_name(value):
    with pytest.raises(ValueError, match="proximity_energy_range_m"):
        MseaParams(proximity_energy_range_m=value)
