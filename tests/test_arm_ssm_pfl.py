"""SSM and PFL, the arm's fourth and fifth controllers: the laws, and one short run each.

Pure math first (``msea_drake.core.ssm``'s path time scaling,
``msea_drake.core.pfl``), then two closed-loop runs of the packaged arm
scenario: SSM never moves towards a body part faster than S_p allows at the
separation it has (checked against the true SceneGraph distances, not the
estimates it acts on), and PFL with a quarter of the hand's force limit
touches at no more than the capped speed.
"""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from msea_drake.core.controllers import ControllerInput, ImpedanceController
from msea_drake.core.iso15066 import body_region, max_transient_speed_m_per_s, reduced_mass_kg
from msea_drake.core.params import ImpedanceGains, RobotLimits
from msea_drake.core.pfl import PflController, PflParams, pfl_speed_limit_m_per_s
from msea_drake.core.ssm import (
    PathTimeScaling,
    SsmController,
    SsmParams,
    SsmPathParams,
    allowed_robot_speed_m_per_s,
    next_path_rate,
    path_rate,
    protective_distance_m,
    speed_estimate_sigma_m_per_s,
)
from msea_drake.humans.regions import human_region
from msea_drake.stack_config import StackConfig

ROBOT = RobotLimits(mass_kg=2.0, max_force_N=200.0, max_jerk_m_per_s3=6500.0)
GAINS = ImpedanceGains(1000.0, 100.0)
HAND = body_region("hand")
FOREARM = body_region("forearm")
SSM = SsmParams(stiffness_N_per_m=1000.0, damping_N_s_per_m=100.0, sensor_uncertainty_m=0.006)


def axis_input(**changes) -> ControllerInput:
    """A tick along u: 2 kg, 200 N, approaching at 0.5 m/s, 5 cm behind the reference."""
    values = dict(
        time_s=1.0,
        position_m=0.0,
        velocity_m_per_s=0.5,
        reference_position_m=0.05,
        effective_mass_kg=2.0,
        max_force_N=200.0,
        separation_distance_m=0.2,
        closing_speed_m_per_s=0.5,
    )
    values.update(changes)
    return ControllerInput(**values)


# ------------------------------------------------------------ path rate


@given(
    allowed=st.floats(0.0, 5.0),
    path_speed=st.floats(-2.0, 2.0),
)
def test_the_path_rate_keeps_the_speed_towards_the_human_within_the_allowed(allowed, path_speed):
    rate = path_rate(allowed, path_speed)
    assert 0.0 <= rate <= 1.0
    assert rate * path_speed <= allowed + 1e-12
    if path_speed <= allowed:
        assert rate == 1.0  # moving away, or slowly enough: never limited
    else:
        assert rate * path_speed == pytest.approx(allowed, rel=1e-12, abs=1e-15)


def test_the_path_rate_takes_the_safe_side_on_bad_input():
    assert path_rate(math.nan, 0.5) == 0.0
    assert path_rate(0.3, math.nan) == 0.0
    assert path_rate(-1.0, 0.5) == 0.0


@given(
    rate=st.floats(0.0, 1.0),
    target=st.floats(0.0, 1.0),
    increase=st.floats(0.01, 100.0),
)
def test_the_rate_falls_at_once_and_rises_at_most_r_dot_t(rate, target, increase):
    period_s = 1e-3
    new = next_path_rate(rate, target, increase, period_s)
    assert 0.0 <= new <= 1.0
    assert new <= target
    assert new <= rate + increase * period_s + 1e-15
    if target <= rate:
        assert new == target


@given(
    separations=st.lists(st.floats(-0.05, 0.5), min_size=1, max_size=4),
    closing=st.floats(-1.0, 1.5),
    robot_speed=st.floats(-0.5, 1.0),
    directions=st.lists(st.floats(-0.7, 0.7), min_size=4, max_size=4),
)
def test_time_scaling_respects_every_obstacles_protective_distance(
    separations, closing, robot_speed, directions
):
    law = PathTimeScaling(SSM, SsmPathParams(max_rate_increase_per_s=1e6))
    obstacles = [
        (separation, closing, robot_speed, direction)
        for separation, direction in zip(separations, directions, strict=False)
    ]
    state = law.step(law.initial_state(), obstacles)
    margin = law.path.human_speed_margin_m_per_s
    for separation, closing_speed, robot, direction in obstacles:
        human = max(closing_speed - robot, 0.0) + margin
        speed = state.rate * direction  # the reference's speed towards it
        if speed > 0.0:
            # S_p at that speed fits in the separation (or the rate is 0).
            assert protective_distance_m(speed, human, SSM) <= separation + 1e-9
    assert state.path_time_s == pytest.approx(state.rate * SSM.control_period_s)


def test_time_scaling_runs_at_full_rate_without_obstacles_and_stops_for_a_stale_one():
    law = PathTimeScaling(SSM)
    state = law.initial_state()
    for _ in range(3):
        state = law.step(state, [])
    assert state.rate == 1.0
    assert state.path_time_s == pytest.approx(3 * SSM.control_period_s)
    # A non-finite separation (stale data): v_allowed = 0, the path stops.
    state = law.step(state, [(math.nan, 0.0, 0.0, 0.3)])
    assert state.rate == 0.0 and state.allowed_speed_m_per_s == 0.0
    # ... and a non-finite speed reads as the ISO 13855 reaching speed.
    state = law.step(state, [(0.5, math.nan, 0.0, 0.3)])
    assert state.human_speed_m_per_s == 2.0


def test_the_human_speed_margin_is_three_sigma_of_the_line_fit_slope():
    # Z_v's default is 3 sigma_v for the arm's sensor; sigma_v is checked
    # against the spread of least-squares slopes through noisy samples.
    rng = np.random.default_rng(0)
    n, period_s, sigma_m = 5, 0.01, 0.002
    times = np.arange(n) * period_s
    slopes = np.polyfit(times, rng.normal(0.0, sigma_m, (n, 20000)), 1)[0]
    predicted = speed_estimate_sigma_m_per_s(sigma_m, n, period_s)
    assert np.std(slopes) == pytest.approx(predicted, rel=0.02)
    assert SsmPathParams().human_speed_margin_m_per_s == pytest.approx(3 * predicted, abs=5e-3)


def test_bad_path_parameters_are_refused_by_name():
    with pytest.raises(ValueError, match="max_rate_increase_per_s"):
        SsmPathParams(max_rate_increase_per_s=0.0)
    with pytest.raises(ValueError, match="human_speed_margin_m_per_s"):
        SsmPathParams(human_speed_margin_m_per_s=-0.1)
    with pytest.raises(ValueError, match="num_samples"):
        speed_estimate_sigma_m_per_s(0.002, 1, 0.01)
    with pytest.raises(ValueError, match="path"):
        PathTimeScaling(SSM, path=2.0)


# --------------------------------------------------- SSM along u, arm mode


def test_without_the_governor_ssm_is_ic_on_the_reference_until_the_stop_binds():
    ssm = SsmController(ROBOT, SSM, govern_reference=False)
    ic = ImpedanceController(ROBOT, GAINS)
    far = axis_input(separation_distance_m=1.0, closing_speed_m_per_s=0.5)
    # Far away (v_allowed > v): the nominal impedance on x_V itself.
    assert ssm.step(ssm.initial_state(), far)[1].force_N == pytest.approx(
        ic.step(ic.initial_state(), far)[1].force_N
    )
    # Within S_p(v): the protective stop brakes at a.
    near = axis_input(separation_distance_m=0.03)
    force = ssm.step(ssm.initial_state(), near)[1].force_N
    assert force == pytest.approx(-2.0 * SSM.deceleration_m_per_s2)


def test_the_human_speed_margin_lowers_the_allowed_speed_along_u():
    plain = SsmController(ROBOT, SSM, govern_reference=False)
    margin = SsmController(ROBOT, SSM, govern_reference=False, human_speed_margin_m_per_s=0.19)
    tick = axis_input(separation_distance_m=0.12, closing_speed_m_per_s=0.5)
    from msea_drake.core.ssm import SsmState

    plain_state = SsmState._make(plain.step(plain.initial_state(), tick)[0])
    margin_state = SsmState._make(margin.step(margin.initial_state(), tick)[0])
    assert margin_state.human_speed_m_per_s == pytest.approx(0.19)
    assert margin_state.allowed_speed_m_per_s == pytest.approx(
        allowed_robot_speed_m_per_s(0.12, 0.19, SSM)
    )
    assert margin_state.allowed_speed_m_per_s < plain_state.allowed_speed_m_per_s
    with pytest.raises(ValueError, match="human_speed_margin_m_per_s"):
        SsmController(ROBOT, SSM, human_speed_margin_m_per_s=-1.0)


# ---------------------------------------------------------------- PFL


@given(mass=st.floats(0.1, 50.0), fraction=st.floats(0.05, 1.0))
def test_pfl_speed_limit_is_annex_a_eq_a6(mass, fraction):
    for region in (HAND, FOREARM):
        mu = reduced_mass_kg(region.effective_mass_kg, mass)
        expected = fraction * region.transient_force_N / math.sqrt(mu * region.stiffness_N_per_m)
        assert pfl_speed_limit_m_per_s(region, mass, fraction) == pytest.approx(expected)
        assert expected == pytest.approx(
            max_transient_speed_m_per_s(
                fraction * region.transient_force_N, mu, region.stiffness_N_per_m
            )
        )
        # The two-mass model's peak at v_max is f F_T: the energy at the limit.
        assert expected * math.sqrt(mu * region.stiffness_N_per_m) == pytest.approx(
            fraction * region.transient_force_N
        )


@given(
    velocity=st.floats(-1.0, 2.0),
    error=st.floats(-0.2, 0.2),
    mass=st.floats(0.5, 10.0),
    fraction=st.floats(0.1, 1.0),
)
def test_pfl_caps_the_next_ticks_approach_speed_and_is_ic_below_the_cap(
    velocity, error, mass, fraction
):
    pfl = PflController(ROBOT, GAINS, PflParams(fraction), regions=(HAND, FOREARM))
    ic = ImpedanceController(ROBOT, GAINS)
    tick = axis_input(
        velocity_m_per_s=velocity,
        reference_position_m=error,
        effective_mass_kg=mass,
        obstacle_index=1,
    )
    force = pfl.step(pfl.initial_state(), tick)[1].force_N
    nominal = ic.step(ic.initial_state(), tick)[1].force_N
    cap = pfl_speed_limit_m_per_s(FOREARM, mass, fraction)
    next_speed = velocity + force * ROBOT.control_period_s / mass  # eq. (1) along u
    assert force <= nominal + 1e-9  # PFL only ever takes force away
    assert abs(force) <= tick.max_force_N + 1e-9
    if next_speed > cap + 1e-9:
        # Only when braking at F_m,u cannot reach the cap in one tick.
        assert force == pytest.approx(-tick.max_force_N)
    if velocity + nominal * ROBOT.control_period_s / mass <= cap:
        assert force == pytest.approx(nominal)  # below the cap: IC


def test_pfl_picks_the_critical_obstacles_region():
    pfl = PflController(ROBOT, GAINS, regions=(HAND, FOREARM, None))
    assert pfl.region_of(0) is HAND and pfl.region_of(1) is FOREARM
    assert pfl.region_of(2) is None  # no region: not capped
    assert pfl.region_of(7) is None  # past the end: the last entry's
    assert pfl.region_of(-1) is HAND  # a bad index: the lowest force limit
    fast = axis_input(velocity_m_per_s=3.0, reference_position_m=0.5)
    for index, region in ((0, HAND), (1, FOREARM)):
        cap = pfl.speed_cap_m_per_s(fast._replace(obstacle_index=index))
        assert cap == pytest.approx(pfl_speed_limit_m_per_s(region, 2.0))
    assert pfl.speed_cap_m_per_s(fast._replace(obstacle_index=2)) == math.inf
    # No regions at all (the slider): IC.
    bare = PflController(ROBOT, GAINS)
    ic = ImpedanceController(ROBOT, GAINS)
    assert bare.step(bare.initial_state(), fast)[1].force_N == pytest.approx(
        ic.step(ic.initial_state(), fast)[1].force_N
    )


def test_pfl_relative_speed_takes_the_human_off_and_a_no_contact_region_stops():
    tick = axis_input(velocity_m_per_s=0.2, closing_speed_m_per_s=0.5)
    relative = PflController(ROBOT, GAINS, PflParams(relative_speed=True), regions=(HAND,))
    limit = pfl_speed_limit_m_per_s(HAND, 2.0)
    assert relative.speed_cap_m_per_s(tick) == pytest.approx(limit - 0.3)
    assert relative.speed_cap_m_per_s(tick._replace(closing_speed_m_per_s=math.nan)) == (
        pytest.approx(max(limit - 2.0, 0.0))
    )
    skull = PflController(ROBOT, GAINS, regions=(human_region("skull"),))
    assert skull.speed_cap_m_per_s(tick) == 0.0


def test_pfl_faults_and_bad_arguments():
    pfl = PflController(ROBOT, GAINS, regions=(HAND,))
    for change in (
        {"position_m": math.nan},
        {"velocity_m_per_s": math.inf},
        {"effective_mass_kg": 0.0},
        {"max_force_N": math.nan},
    ):
        state, output = pfl.step(pfl.initial_state(), axis_input(**change))
        assert output.force_N == 0.0 and state.force_N == 0.0
    # A NaN reference: pure damping, capped.
    output = pfl.step(pfl.initial_state(), axis_input(reference_position_m=math.nan))[1]
    assert output.force_N == pytest.approx(-GAINS.damping_N_s_per_m * 0.5)
    with pytest.raises(ValueError, match="force_limit_fraction"):
        PflParams(force_limit_fraction=0.0)
    with pytest.raises(ValueError, match="force_limit_fraction"):
        PflParams(force_limit_fraction=1.5)
    with pytest.raises(ValueError, match="relative_speed"):
        PflParams(relative_speed="yes")
    with pytest.raises(ValueError, match="regions"):
        PflController(ROBOT, GAINS, regions=("hand",))
    with pytest.raises(ValueError, match="body_regions"):
        StackConfig(body_regions=("hand",))


def test_the_stack_builds_ssm_and_pfl_for_the_scene():
    stack = StackConfig(ic=GAINS, body_regions=(HAND, FOREARM))
    pfl = stack.make_controller("PFL")
    assert pfl.regions == (HAND, FOREARM) and pfl.gains == GAINS
    assert stack.make_controller("SSM").govern_reference  # the slider's governor
    arm = StackConfig(ssm_path=SsmPathParams(human_speed_margin_m_per_s=0.1))
    ssm = arm.make_controller("SSM")
    assert not ssm.govern_reference and ssm.human_speed_margin_m_per_s == 0.1


def test_the_arm_scenario_has_ssm_and_pfl_sections():
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    scenario = load_arm_scenario()
    stack = scenario.stack_config()
    # The ssm section is itself the SsmPathParams (nothing copies its fields).
    assert isinstance(stack.ssm_path, SsmPathParams)
    path = (stack.ssm_path.max_rate_increase_per_s, stack.ssm_path.human_speed_margin_m_per_s)
    assert path == (2.0, 0.19)
    assert (stack.ssm.stiffness_N_per_m, stack.ssm.damping_N_s_per_m) == (
        scenario.ic.stiffness_N_per_m,
        scenario.ic.damping_N_s_per_m,
    )
    assert stack.pfl == PflParams(1.0, False)
    with pytest.raises(ValueError, match="max_rate_increase_per_s"):
        scenario.with_values({"ssm.max_rate_increase_per_s": -1.0})
    with pytest.raises(ValueError, match=r"ssm\.control_period_s"):
        scenario.with_values({"ssm.control_period_s": 0.002})


# --------------------------------------------------------- closed loop

#: Below this approach speed (m/s) the robot counts as stopped: S_p(0.02)
#: exceeds S_p(0) by 0.02 T_r + 0.02^2 / (2 a) + v_h 0.02 / a < 2.5 mm (v_h
#: up to 0.3 m/s), less than the sensor margin Z_d = 6 mm.
STOPPED_M_PER_S = 0.02


def true_separations(built, log, ticks):
    """Per sampled tick and obstacle: the true signed distance (m), by SceneGraph."""
    arm = built.scene.arm
    context = built.diagram.CreateDefaultContext()
    plant_context = arm.plant.GetMyContextFromRoot(context)
    graph_context = arm.scene_graph.GetMyContextFromRoot(context)
    distances = np.empty((len(arm.obstacles), len(ticks)))
    for column, tick in enumerate(ticks):
        arm.plant.SetPositionsAndVelocities(plant_context, log.plant_state[:, tick])
        query = arm.scene_graph.get_query_output_port().Eval(graph_context)
        for i, obstacle in enumerate(arm.obstacles):
            distances[i, column] = min(
                query.ComputeSignedDistancePairClosestPoints(robot, body).distance
                for robot in arm.robot_geometry_ids
                for body in obstacle.geometry_ids
            )
    return distances


@pytest.mark.slow
def test_ssm_on_the_arm_never_moves_faster_than_s_p_allows():
    from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm
    from msea_drake.scenes.arm.job import arm_metrics
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    scenario = load_arm_scenario()
    built = build_arm_diagram(scenario, "SSM")
    # The sweep meets the advancing hand at about 0.6-1.2 s (IC: 1.2 s).
    log = simulate_arm(built, duration_s=1.6)
    ticks = np.arange(300, log.time_s.size, 2)
    distances = true_separations(built, log, ticks)
    params = scenario.stack_config().ssm
    for i in range(len(built.scene.obstacles)):
        u = log.axes[i][:, ticks]
        robot = log.contact_axes[i][3, ticks]  # the closest point's speed along u_i
        human = -np.einsum("ij,ij->j", u, log.obstacle_velocities_m_per_s[i][:, ticks])
        required = np.array(
            [protective_distance_m(v, h, params) for v, h in zip(robot, human, strict=True)]
        )
        moving = robot > STOPPED_M_PER_S
        # Wherever the robot moves towards a body part, the true separation
        # covers S_p at that speed (ISO/TS 15066 eq. 1 with the true v_h)
        # but for Z_d, S_p's own allowance for the distance's error: the law
        # acts on the estimate, and the axis u_i it projects on follows the
        # sensor's closest pair, updated every T_s = 10 ms (measured: 4.2 mm
        # short of S_p for 3 ticks at 0.65 s, when u turned at an update).
        tolerance_m = params.sensor_uncertainty_m
        assert np.all(distances[i, moving] >= required[moving] - tolerance_m), (
            f"obstacle {i}: separation below S_p - Z_d by "
            f"{np.max(required[moving] - tolerance_m - distances[i, moving]) * 1e3:.1f} mm"
        )
    # The path was slowed and stopped (sigma lags t), and the only contact is
    # the hand walking into the stopped robot.
    scaling = log.time_scaling
    assert scaling["rate"].min() == 0.0
    assert scaling["path_time_s"][-1] < log.time_s[-1] - 0.3
    metrics = arm_metrics(built, log, scenario.scene.contact_model)
    assert metrics["path_time_lag_s"] == pytest.approx(log.time_s[-1] - scaling["path_time_s"][-1])
    assert 0.0 < metrics["path_stopped_s"] < log.time_s[-1]
    for contact in metrics["contacts"]:
        assert contact["robot_approach_speed_m_per_s"] <= STOPPED_M_PER_S
        assert contact["closing_speed_m_per_s"] > 0.05  # the person moves in
        assert contact["peak_force_N"] <= contact["quasi_static_force_limit_N"]


@pytest.mark.slow
def test_pfl_on_the_arm_touches_at_no_more_than_the_transient_speed():
    from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm
    from msea_drake.scenes.arm.job import arm_metrics
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    # A quarter of the hand's 280 N: v_max ~0.39 m/s at m_u = 1.5 kg, below
    # the sweep's 0.59 m/s strike of IC, so the cap binds (at f = 1, v_max
    # = 1.56 m/s and PFL is IC on this scenario).
    fraction = 0.25
    scenario = load_arm_scenario().with_values({"pfl.force_limit_fraction": fraction})
    built = build_arm_diagram(scenario, "PFL")
    log = simulate_arm(built, duration_s=2.8)
    metrics = arm_metrics(built, log, scenario.scene.contact_model)
    regions = {obstacle.name: obstacle.body_region for obstacle in built.scene.obstacles}
    contacts = metrics["contacts"]
    assert any(item["start_s"] > 2.4 for item in contacts), "the sweep's strike is missing"
    for contact in contacts:
        region = regions[contact["obstacle"]]
        limit = pfl_speed_limit_m_per_s(region, contact["effective_mass_at_contact_kg"], fraction)
        # The dead-beat cap holds the speed at v_max in the law's model; 1 cm/s
        # covers v_max's change with m_u between the capping tick and the touch.
        assert contact["robot_approach_speed_m_per_s"] <= limit + 0.01
        # The two-mass model's peak at v_max is f F_T; the simulated peak is
        # below it, and far below the region's transient limit.
        assert contact["impact_peak_force_N"] <= fraction * region.transient_force_limit_N
        assert contact["peak_force_N"] <= region.transient_force_limit_N
