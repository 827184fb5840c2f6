"""Each LeafSystem alone with FixValue inputs, and one small closed loop."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from msea_drake.core.braking import BrakingLimits
from msea_drake.core.controllers import (
    ControllerInput,
    ImpedanceController,
    MseaController,
    SeaController,
    slider_input,
)
from msea_drake.core.estimator import EstimatorParams
from msea_drake.core.fsm import Stage, StageSwitchingParams
from msea_drake.core.metric import SafetyMetricParams, safety_metric
from msea_drake.core.params import RobotLimits
from msea_drake.systems.controller import TELEMETRY_FIELDS, TankImpedanceController
from msea_drake.systems.perception import ESTIMATE_FIELDS, PerceptionEstimator
from msea_drake.systems.stage_fsm import DECISION_FIELDS, METRIC_FIELDS, StageFsm

ROBOT = RobotLimits()
ESTIMATOR = EstimatorParams()
METRIC = SafetyMetricParams(
    BrakingLimits.from_force_limit(1.0, 100.0, 1000.0, 1e-3), estimator=ESTIMATOR
)


def _advance(system, context, time_s):
    simulator = Simulator(system, context)
    simulator.AdvanceTo(time_s)
    return simulator


# ----------------------------------------------------------- PerceptionEstimator


def test_perception_estimator_holds_a_static_range():
    system = PerceptionEstimator(ESTIMATOR)
    context = system.CreateDefaultContext()
    system.GetInputPort("range_m").FixValue(context, [0.8])
    system.GetInputPort("range_valid").FixValue(context, [1.0])
    _advance(system, context, 0.105)
    estimate = system.GetOutputPort("estimate").Eval(context)
    # Noise-free line fit: d_S = 0.8 - 3 sigma_floor (the floor: 5 mm).
    assert estimate[0] == pytest.approx(0.8 - 3 * ESTIMATOR.noise_sigma_floor_m, abs=1e-12)
    assert estimate[1] == pytest.approx(0.0, abs=1e-9)
    assert estimate[3] == ESTIMATOR.window_size
    # Newest sample at the last multiple of T_s (0.1 s); age 5 ms.
    assert estimate[ESTIMATE_FIELDS.index("newest_sample_time_s")] == pytest.approx(0.1)
    assert system.GetOutputPort("sample_age_s").Eval(context)[0] == pytest.approx(0.005)


def test_perception_estimator_sample_and_hold_and_closing_speed():
    """Outputs change only at multiples of T_s; the slope gives the closing speed."""
    from pydrake.systems.primitives import Adder, Sine

    builder = DiagramBuilder()
    # range(t) = 1.0 - 0.5 t (a ramp made of a constant and a slow sine's
    # derivative would be overkill: use 1 + 0.5 sin(-t) ~ 1 - 0.5 t near 0).
    sine = builder.AddSystem(Sine(amplitude=0.5, frequency=-1.0, phase=0.0, size=1))
    offset = builder.AddSystem(ConstantVectorSource([1.0]))
    adder = builder.AddSystem(Adder(2, 1))
    valid = builder.AddSystem(ConstantVectorSource([1.0]))
    estimator = builder.AddSystem(PerceptionEstimator(ESTIMATOR))
    builder.Connect(sine.get_output_port(0), adder.get_input_port(0))
    builder.Connect(offset.get_output_port(), adder.get_input_port(1))
    builder.Connect(adder.get_output_port(), estimator.GetInputPort("range_m"))
    builder.Connect(valid.get_output_port(), estimator.GetInputPort("range_valid"))
    logger = LogVectorOutput(estimator.GetOutputPort("estimate"), builder, 1e-3)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.3)
    log = logger.FindLog(simulator.get_context())
    times, data = log.sample_times(), log.data()
    changed = np.flatnonzero(np.any(np.diff(data[:4], axis=1) != 0, axis=0)) + 1
    # Every change happens at a multiple of T_s = 20 ms. A logger publishing
    # at t sees the state before the discrete update at t, so a change made
    # at k T_s shows up in the sample at k T_s + 1 ms.
    phase = np.mod(times[changed] - 1e-3 + 1e-9, ESTIMATOR.sample_period_s)
    assert np.all(phase < 1e-6), times[changed]
    assert len(changed) >= 10
    # Closing speed ~ 0.5 cos(t) at the window's mean time (t - 40 ms).
    assert data[1, -1] == pytest.approx(0.5 * math.cos(0.3 - 0.04), rel=0.02)


def _dropped_after(params, valid_until_s=0.1, end_s=0.2):
    system = PerceptionEstimator(params)
    context = system.CreateDefaultContext()
    system.GetInputPort("range_m").FixValue(context, [0.8])
    system.GetInputPort("range_valid").FixValue(context, [1.0])
    simulator = _advance(system, context, valid_until_s)
    system.GetInputPort("range_valid").FixValue(context, [0.0])
    system.GetInputPort("range_m").FixValue(context, [math.nan])
    simulator.AdvanceTo(end_s)
    return system.GetOutputPort("estimate").Eval(context)


def test_perception_estimator_fails_safe_on_dropped_samples():
    # With unseen_human_speed_m_per_s None: the newest valid sample is
    # 120 ms old (> 3 T_s), so the estimate is the fail-safe, distance 0.
    estimate = _dropped_after(dataclasses.replace(ESTIMATOR, unseen_human_speed_m_per_s=None))
    assert estimate[0] == 0.0 and estimate[3] == 0.0
    assert np.all(np.isfinite(estimate))


def test_perception_estimator_holds_a_stale_estimate_for_the_metric_to_age():
    # By default the stale window's last estimate is held with its sample
    # time; eq. (7) reads it less (v_h + robot speed) x age (issue 29).
    estimate = _dropped_after(ESTIMATOR)
    newest_s = estimate[ESTIMATE_FIELDS.index("newest_sample_time_s")]
    # The sample due at 0.1 s is the first one dropped (AdvanceTo(0.1) leaves
    # the event at 0.1 s to the next step).
    assert newest_s == pytest.approx(0.08)
    assert estimate[3] == ESTIMATOR.window_size
    assert estimate[0] == pytest.approx(0.8 - 3 * ESTIMATOR.noise_sigma_floor_m, abs=1e-12)
    age_s = 0.2 - newest_s
    metric = safety_metric(estimate[0], estimate[1], estimate[3], age_s, 0.3, 0.0, METRIC)
    assert not metric.perceived
    assert metric.perceived_distance_m == pytest.approx(
        estimate[0] - (ESTIMATOR.unseen_human_speed_m_per_s + 0.3) * age_s, abs=1e-12
    )


# -------------------------------------------------------------------- StageFsm


def _axis(velocity, mass=1.0, max_force=100.0, position=0.0, reference=0.0):
    return [mass, max_force, position, velocity, reference]


def _fsm_context(system, distance_m, closing_m_per_s, velocity, force_N=0.0, contact_N=0.0):
    """One obstacle; the approach acceleration is (F_C + F_I) / m_R (eq. 1)."""
    context = system.CreateDefaultContext()
    system.GetInputPort("perception").FixValue(
        context, [distance_m, closing_m_per_s, 0.005, 5.0, 0.0]
    )
    system.GetInputPort("contact_axes").FixValue(context, _axis(velocity))
    system.GetInputPort("approach_acceleration_m_per_s2").FixValue(
        context, [(force_N + contact_N) / ROBOT.mass_kg]
    )
    port = system.GetInputPort("interaction_force_N")
    port.FixValue(context, [contact_N] + [0.0] * (port.size() - 1))
    return context


def test_stage_fsm_computes_eq7_and_switches():
    system = StageFsm(METRIC, StageSwitchingParams(), 1e-3)
    # Far: Stage I, and the metric output equals the core's eq. (7).
    context = _fsm_context(system, 1.0, 1.0, 1.0)
    _advance(system, context, 0.0105)
    assert system.GetOutputPort("stage").Eval(context)[0] == Stage.FREE_MOTION
    expected = safety_metric(1.0, 1.0, 5, context.get_time() - 1e-3 * 10, 1.0, 0.0, METRIC)
    metric = system.GetOutputPort("safety_metric").Eval(context)
    np.testing.assert_allclose(metric[:5], expected[:5], atol=1e-12)
    assert METRIC_FIELDS[0] == "safety_metric_m"
    # Close and fast: d <= 0 -> Stage II.
    context = _fsm_context(system, 0.2, 2.0, 2.0)
    _advance(system, context, 0.002)
    assert system.GetOutputPort("stage").Eval(context)[0] == Stage.COLLISION_EXPECTED
    assert system.GetOutputPort("safety_metric_m").Eval(context)[0] < 0.0
    assert system.GetOutputPort("num_switches").Eval(context)[0] == 1
    # Contact force above F_delta -> Stage III.
    context = _fsm_context(system, 0.0, 0.0, 0.0, contact_N=-1.0)
    _advance(system, context, 0.002)
    assert system.GetOutputPort("stage").Eval(context)[0] == Stage.AT_CONTACT


@pytest.mark.parametrize("unseen_speed, critical", [(2.0, 0), (None, 1)])
def test_a_stale_far_obstacle_does_not_take_the_axis_from_a_near_one(unseen_speed, critical):
    """Obstacle 0 fresh at 0.3 m; obstacle 1 last read at 1.0 m, 70 ms ago.

    Read as adjacent (the immediate fail-safe, v_h None), the stale one is
    critical and the law would act along its axis; read as 1.0 m less what
    the gap can have closed in 70 ms (issue 29), the near one stays critical.
    """
    estimator = dataclasses.replace(ESTIMATOR, unseen_human_speed_m_per_s=unseen_speed)
    params = dataclasses.replace(METRIC, estimator=estimator)
    system = StageFsm(params, StageSwitchingParams(), 1e-3, num_obstacles=2)
    context = system.CreateDefaultContext()
    stale_age_s = 0.07
    assert stale_age_s > estimator.max_sample_age_s
    system.GetInputPort("perception").FixValue(
        context, [0.3, 0.0, 0.005, 5.0, 0.0, 1.0, 0.0, 0.005, 5.0, -stale_age_s]
    )
    system.GetInputPort("contact_axes").FixValue(context, _axis(0.2) + _axis(0.2))
    system.GetInputPort("approach_acceleration_m_per_s2").FixValue(context, [0.0, 0.0])
    system.GetInputPort("interaction_force_N").FixValue(context, [0.0])
    _advance(system, context, 0.0005)
    assert system.GetOutputPort("critical_obstacle").Eval(context)[0] == critical


def test_stage_fsm_takes_the_norm_of_a_vector_interaction_force():
    """An arm feeds the contact force in world (3); Stage III needs its norm > F_delta."""
    system = StageFsm(METRIC, StageSwitchingParams(), 1e-3, interaction_force_size=3)
    assert system.GetInputPort("interaction_force_N").size() == 3
    margin_N = StageSwitchingParams().force_margin_N
    stages = []
    for force_N in ([0.0, 0.0, 0.0], [0.6 * margin_N, -0.6 * margin_N, 0.0], [0.0, 0.0, -2.0]):
        context = _fsm_context(system, 0.0, 0.0, 0.0)
        system.GetInputPort("interaction_force_N").FixValue(context, force_N)
        _advance(system, context, 0.002)
        stages.append(system.GetOutputPort("stage").Eval(context)[0])
    # |(0.6, -0.6, 0)| F_delta = 0.85 F_delta: below the margin, unlike 2 N.
    assert stages[0] != Stage.AT_CONTACT
    assert stages[1] != Stage.AT_CONTACT
    assert stages[2] == Stage.AT_CONTACT


def test_stage_fsm_uses_the_axis_force_limit_per_tick():
    """a_m = F_m,u / m_u of the input (eq. 8), not a constant robot mass."""
    system = StageFsm(METRIC, StageSwitchingParams(), 1e-3)
    braking = []
    for mass_kg in (1.0, 4.0):
        context = _fsm_context(system, 1.0, 1.0, 1.0)
        system.GetInputPort("contact_axes").FixValue(context, _axis(1.0, mass=mass_kg))
        _advance(system, context, 0.0105)
        braking.append(
            system.GetOutputPort("safety_metric").Eval(context)[
                METRIC_FIELDS.index("braking_distance_m")
            ]
        )
        limits = BrakingLimits.from_force_limit(mass_kg, 100.0, 1000.0, 1e-3)
        expected = safety_metric(
            1.0, 1.0, 5, 0.01, 1.0, 0.0, dataclasses.replace(METRIC, braking=limits)
        )
        assert braking[-1] == pytest.approx(expected.braking_distance_m, rel=1e-12)
    # Four times the mass, a quarter of the deceleration: a longer stop.
    assert braking[1] > braking[0]


def test_stage_fsm_picks_the_most_critical_obstacle():
    system = StageFsm(METRIC, StageSwitchingParams(), 1e-3, num_obstacles=2)
    context = system.CreateDefaultContext()
    far = [1.2, 0.5, 0.005, 5.0, 0.0]
    near = [0.4, 0.5, 0.005, 5.0, 0.0]
    system.GetInputPort("perception").FixValue(context, far + near)
    system.GetInputPort("contact_axes").FixValue(context, _axis(0.5) + _axis(0.5))
    system.GetInputPort("approach_acceleration_m_per_s2").FixValue(context, [0.0, 0.0])
    system.GetInputPort("interaction_force_N").FixValue(context, [0.0])
    _advance(system, context, 0.0015)
    assert system.GetOutputPort("critical_obstacle").Eval(context)[0] == 1
    metric = system.GetOutputPort("safety_metric").Eval(context)
    assert metric[METRIC_FIELDS.index("perceived_distance_m")] == pytest.approx(0.4)
    decision = system.GetOutputPort("decision").Eval(context)
    assert decision[DECISION_FIELDS.index("critical_obstacle")] == 1
    # Swap them: the first one is now critical.
    system.GetInputPort("perception").FixValue(context, near + far)
    _advance(system, context, 0.003)
    assert system.GetOutputPort("critical_obstacle").Eval(context)[0] == 0


def test_stage_fsm_nan_inputs_go_conservative():
    system = StageFsm(METRIC, StageSwitchingParams(), 1e-3)
    context = _fsm_context(system, math.nan, math.nan, math.nan, math.nan, math.nan)
    system.GetInputPort("perception").FixValue(context, [math.nan] * 5)
    system.GetInputPort("contact_axes").FixValue(context, [math.nan] * 5)
    _advance(system, context, 0.005)
    assert system.GetOutputPort("stage").Eval(context)[0] == Stage.AT_CONTACT
    assert np.all(np.isfinite(system.GetOutputPort("safety_metric").Eval(context)))


# ------------------------------------------------------ TankImpedanceController


def _decision(stage, available_m=math.inf, critical=0.0):
    metric = dict.fromkeys(METRIC_FIELDS, 0.0)
    metric["available_distance_m"] = available_m
    return [stage, critical, *metric.values()]


@pytest.mark.parametrize(
    "core", [ImpedanceController(ROBOT), SeaController(ROBOT), MseaController(ROBOT)]
)
def test_controller_force_equals_the_core_step(core):
    system = TankImpedanceController(core)
    context = system.CreateDefaultContext()
    system.GetInputPort("contact_axes").FixValue(context, _axis(0.5, position=0.1, reference=0.4))
    system.GetInputPort("decision").FixValue(context, _decision(1.0, 1.0))
    force = system.GetOutputPort("force_N").Eval(context)[0]
    _, expected = core.step(core.initial_state(), slider_input(ROBOT, 0.0, 0.1, 0.5, 0.4, 1, 1.0))
    assert force == pytest.approx(expected.force_N, abs=1e-12)
    # After one tick the latched telemetry holds that tick.
    _advance(system, context, 0.0005)
    telemetry = system.GetOutputPort("telemetry").Eval(context)
    assert telemetry[TELEMETRY_FIELDS.index("force_N")] == pytest.approx(expected.force_N)
    assert system.GetOutputPort("applied_force_N").Eval(context)[0] == pytest.approx(
        expected.force_N
    )


def test_controller_acts_along_the_critical_axis():
    """Two axes: the decision's critical index selects m_u, F_m,u and the state."""
    core = ImpedanceController(ROBOT)
    system = TankImpedanceController(core, num_obstacles=2)
    context = system.CreateDefaultContext()
    first = _axis(0.5, position=0.1, reference=0.4)
    second = _axis(-0.2, max_force=3.0, position=0.0, reference=1.0)
    system.GetInputPort("contact_axes").FixValue(context, first + second)
    for critical, (position, velocity, reference, limit) in (
        (0, (0.1, 0.5, 0.4, 100.0)),
        (1, (0.0, -0.2, 1.0, 3.0)),
    ):
        system.GetInputPort("decision").FixValue(context, _decision(1.0, critical=critical))
        force = system.GetOutputPort("force_N").Eval(context)[0]
        _, expected = core.step(
            core.initial_state(),
            ControllerInput(0.0, position, velocity, reference, 1.0, limit),
        )
        assert force == pytest.approx(expected.force_N, abs=1e-12)
    assert abs(force) == 3.0  # the second axis's force limit


def test_tank_takes_no_work_across_a_switch_of_axis():
    """Each axis has its own coordinate: a switch is no displacement.

    Found by an arm campaign: when the critical obstacle changed at Stage III
    entry, F (x_new_axis - x_old_axis) drained the tank from 2 J to -0.5 J in
    one tick.
    """
    system = TankImpedanceController(MseaController(ROBOT), num_obstacles=2)
    context = system.CreateDefaultContext()
    tank = TELEMETRY_FIELDS.index("tank_energy_J")
    force = TELEMETRY_FIELDS.index("force_N")
    axes = system.GetInputPort("contact_axes")
    decision = system.GetInputPort("decision")
    # At rest on both axes (no damping flow), 2 m apart in coordinates.
    first = _axis(0.0, position=0.0, reference=0.05)
    axes.FixValue(context, first + _axis(0.0, position=2.0, reference=2.05))
    decision.FixValue(context, _decision(3.0, critical=0))
    simulator = _advance(system, context, 0.0105)
    before = system.GetOutputPort("telemetry").Eval(context).copy()
    assert before[force] > 0.1  # the spring pushes along the axis
    decision.FixValue(context, _decision(3.0, critical=1))
    simulator.AdvanceTo(0.0115)
    after_switch = system.GetOutputPort("telemetry").Eval(context).copy()
    assert after_switch[tank] == pytest.approx(before[tank], abs=1e-12)
    # On the same axis the work is still booked: 1 mm along the force.
    axes.FixValue(context, first + _axis(0.0, position=2.001, reference=2.05))
    simulator.AdvanceTo(0.0125)
    moved = system.GetOutputPort("telemetry").Eval(context)
    work_J = after_switch[force] * 0.001
    # The exact work of the held force (measured: 1.5e-13 relative, rounding
    # of the tank's difference of two ~12.5 J levels).
    assert before[tank] - moved[tank] == pytest.approx(work_J, rel=1e-9)


def test_controller_nan_state_gives_zero_force():
    system = TankImpedanceController(MseaController(ROBOT))
    context = system.CreateDefaultContext()
    system.GetInputPort("contact_axes").FixValue(context, _axis(0.5, position=math.nan))
    system.GetInputPort("decision").FixValue(context, [math.nan] * len(DECISION_FIELDS))
    assert system.GetOutputPort("force_N").Eval(context)[0] == 0.0
    _advance(system, context, 0.01)
    assert np.all(np.isfinite(system.GetOutputPort("telemetry").Eval(context)))


@pytest.mark.parametrize("bad_mass", [0.0, -1.0, math.nan, math.inf])
def test_controller_bad_effective_mass_gives_zero_force(bad_mass):
    system = TankImpedanceController(MseaController(ROBOT))
    context = system.CreateDefaultContext()
    system.GetInputPort("contact_axes").FixValue(context, _axis(0.5, mass=bad_mass, reference=1))
    system.GetInputPort("decision").FixValue(context, _decision(1.0))
    assert system.GetOutputPort("force_N").Eval(context)[0] == 0.0


def test_bad_construction_is_refused():
    with pytest.raises(ValueError, match="controller"):
        TankImpedanceController("MSEA")
    with pytest.raises(ValueError, match="control_period_s"):
        TankImpedanceController(ImpedanceController(ROBOT), control_period_s=0.0)
    with pytest.raises(ValueError, match="num_obstacles"):
        TankImpedanceController(ImpedanceController(ROBOT), num_obstacles=0)
    with pytest.raises(ValueError, match="params"):
        PerceptionEstimator(object())
    with pytest.raises(ValueError, match="control_period_s"):
        StageFsm(METRIC, StageSwitchingParams(), 0.0)
    with pytest.raises(ValueError, match="metric_params"):
        StageFsm((METRIC,), StageSwitchingParams(), 1e-3, num_obstacles=2)
    with pytest.raises(ValueError, match="interaction_force_size"):
        StageFsm(METRIC, StageSwitchingParams(), 1e-3, interaction_force_size=0)


# ------------------------------------------------------------ small closed loop


def _closed_loop(duration_s=1.5):
    """A point mass (Drake double integrator) under MSEA, FSM and estimator."""
    from pydrake.systems.primitives import Adder, AffineSystem, Gain, Integrator, Multiplexer

    builder = DiagramBuilder()
    velocity = builder.AddSystem(Integrator(1))
    position = builder.AddSystem(Integrator(1))
    state = builder.AddSystem(Multiplexer([1, 1]))
    controller = builder.AddSystem(TankImpedanceController(MseaController(ROBOT)))
    fsm = builder.AddSystem(StageFsm(METRIC, StageSwitchingParams(), 1e-3))
    estimator = builder.AddSystem(PerceptionEstimator(ESTIMATOR))
    wall = builder.AddSystem(ConstantVectorSource([1.0]))  # obstacle at x = 1 m
    valid = builder.AddSystem(ConstantVectorSource([1.0]))
    # Identity projection: [m, F_m, x, v, x_V = 1.5 (behind the wall)].
    axes = builder.AddSystem(
        AffineSystem(
            A=np.zeros((0, 0)),
            B=np.zeros((0, 2)),
            f0=np.zeros(0),
            C=np.zeros((5, 0)),
            D=np.array([[0, 0], [0, 0], [1, 0], [0, 1], [0, 0]], dtype=float),
            y0=np.array([ROBOT.mass_kg, ROBOT.max_force_N, 0.0, 0.0, 1.5]),
        )
    )
    acceleration = builder.AddSystem(Gain(1.0 / ROBOT.mass_kg, 1))
    negate = builder.AddSystem(Gain(-1.0, 1))
    gap = builder.AddSystem(Adder(2, 1))
    zero = builder.AddSystem(ConstantVectorSource([0.0]))
    builder.Connect(controller.GetOutputPort("force_N"), velocity.get_input_port())
    builder.Connect(velocity.get_output_port(), position.get_input_port())
    builder.Connect(position.get_output_port(), state.get_input_port(0))
    builder.Connect(velocity.get_output_port(), state.get_input_port(1))
    builder.Connect(position.get_output_port(), negate.get_input_port())
    builder.Connect(wall.get_output_port(), gap.get_input_port(0))
    builder.Connect(negate.get_output_port(), gap.get_input_port(1))
    builder.Connect(gap.get_output_port(), estimator.GetInputPort("range_m"))
    builder.Connect(valid.get_output_port(), estimator.GetInputPort("range_valid"))
    builder.Connect(state.get_output_port(), axes.get_input_port())
    builder.Connect(controller.GetOutputPort("applied_force_N"), acceleration.get_input_port())
    builder.Connect(estimator.GetOutputPort("estimate"), fsm.GetInputPort("perception"))
    builder.Connect(axes.get_output_port(), fsm.GetInputPort("contact_axes"))
    builder.Connect(
        acceleration.get_output_port(), fsm.GetInputPort("approach_acceleration_m_per_s2")
    )
    builder.Connect(zero.get_output_port(), fsm.GetInputPort("interaction_force_N"))
    builder.Connect(axes.get_output_port(), controller.GetInputPort("contact_axes"))
    builder.Connect(fsm.GetOutputPort("decision"), controller.GetInputPort("decision"))
    stage_log = LogVectorOutput(fsm.GetOutputPort("stage"), builder, 1e-3)
    state_log = LogVectorOutput(state.get_output_port(), builder, 1e-3)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration_s)
    context = simulator.get_context()
    return stage_log.FindLog(context).data()[0], state_log.FindLog(context).data()


def test_small_closed_loop_brakes_before_a_wall():
    """Reference 0.5 m behind a wall at 1 m: Stage II engages and the robot
    slows down before the wall (no contact model here: the point mass would
    pass through, so reaching the wall slowly is the check)."""
    stages, states = _closed_loop()
    assert stages[0] == Stage.FREE_MOTION
    assert Stage.COLLISION_EXPECTED in stages
    entry = int(np.argmax(stages == Stage.COLLISION_EXPECTED))
    # Speed at the wall (x = 1) is well below the free-motion peak speed.
    peak_speed = np.max(states[1, :entry])
    at_wall = np.flatnonzero(states[0] >= 1.0)
    speed_at_wall = states[1, at_wall[0]] if at_wall.size else 0.0
    assert speed_at_wall < 0.5 * peak_speed


def test_closed_loop_is_deterministic():
    """All run state lives in the Context: two runs give identical logs."""
    first = _closed_loop(0.5)
    second = _closed_loop(0.5)
    np.testing.assert_array_equal(first[1], second[1])
