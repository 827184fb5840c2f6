"""Tests of the Section V scene: contact law (eqs. (2)-(3)), obstacle path."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    LogVectorOutput,
    MatrixGain,
)

from msea_drake.core.sinusoid import Sinusoid
from msea_drake.scenes.slider.world import (
    DEFAULT_URDF_DIRECTORY,
    MAX_CLEAN_PENETRATION_M,
    OBSTACLE_URDF_FILENAME,
    ROBOT_URDF_FILENAME,
    SliderSceneConfig,
    add_slider_scene,
    series_stiffness_N_per_m,
    split_contact_stiffness_N_per_m,
)
from msea_drake.systems.obstacle_path import ObstaclePathSource

#: The Section V obstacle held still at x_O = 2.5 m.
STATIC_OBSTACLE = Sinusoid(offset_m=2.5, amplitude_m=0.0)


def _simulate(config, push_force_N, damping_N_s_per_m, duration_s):
    """Runs the scene with F_C = push - b xdot_R and logs every plant step.

    Returns:
        (times_s, x_R, x_O, xdot_O, F_I, scene, root_context).
    """
    builder = DiagramBuilder()
    scene = add_slider_scene(builder, config)
    push = builder.AddSystem(ConstantVectorSource([push_force_N]))
    damper = builder.AddSystem(MatrixGain(np.array([[0.0, -damping_N_s_per_m]])))
    adder = builder.AddSystem(Adder(2, 1))
    builder.Connect(scene.robot_state_output_port, damper.get_input_port())
    builder.Connect(push.get_output_port(), adder.get_input_port(0))
    builder.Connect(damper.get_output_port(), adder.get_input_port(1))
    builder.Connect(adder.get_output_port(), scene.robot_actuation_input_port)
    period_s = config.plant_time_step_s
    robot_log = LogVectorOutput(scene.robot_state_output_port, builder, period_s)
    obstacle_log = LogVectorOutput(scene.obstacle_state_output_port, builder, period_s)
    force_log = LogVectorOutput(scene.interaction_force_output_port, builder, period_s)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    scene.set_initial_state(context)
    simulator.AdvanceTo(duration_s)
    times_s = robot_log.FindLog(context).sample_times()
    robot = robot_log.FindLog(context).data()
    obstacle = obstacle_log.FindLog(context).data()
    force = force_log.FindLog(context).data()[0]
    return times_s, robot[0], obstacle[0], obstacle[1], force, scene, context


def test_series_stiffness_formula():
    # Eq. (3) by hand: 1 / (1/200 + 1/200) = 100; 1 / (1/400 + 1/(400/3)) = 100.
    assert series_stiffness_N_per_m(200.0, 200.0) == pytest.approx(100.0, rel=1e-15)
    k_R, k_O = split_contact_stiffness_N_per_m(100.0, 3.0)
    assert (k_R, k_O) == pytest.approx((400.0, 400.0 / 3.0), rel=1e-15)
    assert k_R / k_O == pytest.approx(3.0, rel=1e-15)
    assert series_stiffness_N_per_m(k_R, k_O) == pytest.approx(100.0, rel=1e-14)


@pytest.mark.parametrize(("stiffness_N_per_m", "ratio"), [(100.0, 1.0), (250.0, 3.0), (100.0, 0.2)])
def test_static_push_force_is_series_stiffness_times_penetration(stiffness_N_per_m, ratio):
    push_force_N = 20.0
    config = SliderSceneConfig(
        contact_stiffness_N_per_m=stiffness_N_per_m,
        robot_to_obstacle_stiffness_ratio=ratio,
        obstacle_path=STATIC_OBSTACLE,
        robot_initial_position_m=2.5,  # touching the static obstacle
    )
    # b = 20 N s/m damps the contact oscillation (zeta >= 0.63) so that 3 s
    # is steady state to ~1e-8 relative.
    _, x_R, x_O, _, force_N, scene, context = _simulate(config, push_force_N, 20.0, 3.0)

    # The per-geometry stiffnesses really are k_R, k_O (not k_m on both), so
    # the match below checks Drake's series combination, eq. (3).
    inspector = scene.scene_graph.model_inspector()
    k_R = inspector.GetProximityProperties(scene.robot_geometry_id).GetProperty(
        "material", "point_contact_stiffness"
    )
    k_O = inspector.GetProximityProperties(scene.obstacle_geometry_id).GetProperty(
        "material", "point_contact_stiffness"
    )
    assert k_R / k_O == pytest.approx(ratio, rel=1e-12)
    assert series_stiffness_N_per_m(k_R, k_O) == pytest.approx(stiffness_N_per_m, rel=1e-12)

    penetration_m = x_R[-1] - x_O[-1]
    # Eq. (2) with the obstacle pushing back: F_I = -k_m (x_R - x_O).
    # Measured agreement ~8e-10 relative (at rest the small dissipation
    # adds nothing); 1e-6 leaves three orders of margin.
    assert force_N[-1] == pytest.approx(-stiffness_N_per_m * penetration_m, rel=1e-6)
    assert force_N[-1] == pytest.approx(-push_force_N, rel=0.02)
    # Steady state: the whole last 0.5 s within 1e-4 N of -20 N.
    assert np.max(np.abs(force_N[-500:] + push_force_N)) < 1e-4
    # The scene's accessor reads the same plant state the logger sampled last.
    assert scene.robot_position_m(context) == x_R[-1]


def test_impact_force_follows_contact_law_at_every_step():
    # The robot starts 0.2 m away at rest and is pushed by 20 N (no damper):
    # it hits at 2 m/s and penetrates ~0.55 m, a harder contact than Section V's.
    config = SliderSceneConfig(obstacle_path=STATIC_OBSTACLE, robot_initial_position_m=2.3)
    _, x_R, x_O, _, force_N, _, _ = _simulate(config, 20.0, 0.0, 1.0)
    penetration_m = np.maximum(x_R - x_O, 0.0)
    spring_force_N = -config.contact_stiffness_N_per_m * penetration_m
    peak_force_N = np.max(np.abs(force_N))
    assert peak_force_N > 50.0  # the contact really happened
    assert np.max(penetration_m) < MAX_CLEAN_PENETRATION_M
    # Differences come from the Hunt-Crossley term k delta d deltadot (d =
    # 1e-3 s/m: <= 0.3 % at 2.8 m/s) and from the step in which contact
    # starts or ends (k v dt = 0.28 N): measured 0.5 % of the peak.
    assert np.max(np.abs(force_N - spring_force_N)) < 0.02 * peak_force_N
    # At the force peak the penetration rate is ~0: measured 3e-5 relative.
    assert peak_force_N == pytest.approx(np.max(np.abs(spring_force_N)), rel=1e-3)
    # Sign convention of eq. (2): the obstacle only ever pushes back.
    assert np.all(force_N <= 0.0)


def test_obstacle_tracks_path_and_free_robot_stays_at_rest():
    # Section V: x_O(t) = 2.5 - sin t over 4 pi s; robot at 0 with F_C = 0.
    config = SliderSceneConfig()
    times_s, x_R, x_O, xdot_O, force_N, _, _ = _simulate(config, 0.0, 0.0, 4.0 * math.pi)
    assert times_s[-1] == pytest.approx(4.0 * math.pi, abs=2e-3)
    path = config.obstacle_path
    expected_m = np.array([path.position_m(t) for t in times_s])
    expected_m_per_s = np.array([path.velocity_m_per_s(t) for t in times_s])
    # Required < 1 mm; with the one-step lookahead the PD tracks to ~5e-10 m
    # (without it the lag would be 1 mm at 1 m/s).
    assert np.max(np.abs(x_O - expected_m)) < 1e-6
    # The plant's velocity is the step average, off by a dt / 2 = 0.5 mm/s.
    assert np.max(np.abs(xdot_O - expected_m_per_s)) < 1e-3
    # The gap never falls below 1.5 m: no spurious contact, no motion.
    assert np.all(force_N == 0.0)
    assert np.all(x_R == 0.0)


def test_obstacle_tracks_path_while_in_contact():
    # The robot is pushed (30 N, damped) against the moving obstacle and
    # rides it for half a period, penetration ~0.3 m.
    config = SliderSceneConfig(robot_initial_position_m=2.5)
    times_s, x_R, x_O, _, force_N, _, _ = _simulate(config, 30.0, 20.0, math.pi)
    path = config.obstacle_path
    expected_m = np.array([path.position_m(t) for t in times_s])
    in_contact = force_N < 0.0
    assert np.mean(in_contact) > 0.9
    # PD error ~ |F_I| / p = 40 N / 1e7 N/m = 4 um: assert 10x that.
    assert np.max(np.abs(x_O - expected_m)) < 4e-5
    spring_force_N = -config.contact_stiffness_N_per_m * np.maximum(x_R - x_O, 0.0)
    assert np.max(np.abs(force_N - spring_force_N)) < 0.02 * np.max(np.abs(force_N))


def test_set_initial_state_sets_velocities_and_positions():
    config = SliderSceneConfig(
        robot_initial_position_m=0.3,
        robot_initial_velocity_m_per_s=0.7,
        obstacle_path=Sinusoid(offset_m=2.5, amplitude_m=-1.0, phase_rad=0.5),
    )
    builder = DiagramBuilder()
    scene = add_slider_scene(builder, config)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = scene.plant.GetMyContextFromRoot(context)
    # Default context: positions right (plant defaults), velocities zero.
    assert scene.obstacle_position_m(context) == pytest.approx(2.5 - math.sin(0.5))
    assert scene.obstacle_joint.get_translation_rate(plant_context) == 0.0
    scene.set_initial_state(context)
    assert scene.robot_position_m(context) == 0.3
    assert scene.robot_joint.get_translation_rate(plant_context) == 0.7
    assert scene.obstacle_joint.get_translation_rate(plant_context) == pytest.approx(
        -math.cos(0.5), rel=1e-15
    )
    # Joint coordinate is shifted by the path offset (see the module docstring).
    assert scene.obstacle_joint.get_translation(plant_context) == pytest.approx(
        -math.sin(0.5), rel=1e-15
    )


def test_actuation_is_clamped_to_max_force():
    # 150 N asked, F_m = 100 N: free flight for 0.2 s covers a t^2 / 2 = 2 m
    # with a = 100 m/s^2, i.e. before the robot reaches the obstacle.
    config = SliderSceneConfig(obstacle_path=Sinusoid(offset_m=10.0, amplitude_m=0.0))
    times_s, x_R, *_ = _simulate(config, 150.0, 0.0, 0.2)
    # Symplectic Euler: x_n = a dt^2 n (n + 1) / 2, exact for F_m = 100 N.
    step_count = round(times_s[-1] / config.plant_time_step_s)
    dt = config.plant_time_step_s
    expected_m = 100.0 * dt**2 * step_count * (step_count + 1) / 2.0
    assert x_R[-1] == pytest.approx(expected_m, rel=1e-9)


def test_default_urdf_files_parse_and_hold_the_default_numbers():
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=1e-3, contact_model="point"), DiagramBuilder()
    )
    parser = Parser(plant)
    (robot,) = parser.AddModels(str(DEFAULT_URDF_DIRECTORY / ROBOT_URDF_FILENAME))
    (obstacle,) = parser.AddModels(str(DEFAULT_URDF_DIRECTORY / OBSTACLE_URDF_FILENAME))
    plant.Finalize()
    defaults = SliderSceneConfig()
    assert plant.GetBodyByName("robot_body").default_mass() == defaults.robot_mass_kg
    assert plant.GetBodyByName("obstacle_body").default_mass() == defaults.obstacle_mass_kg
    actuator = plant.GetJointActuatorByName("robot_actuator", robot)
    assert actuator.effort_limit() == defaults.max_force_N
    gains = plant.GetJointActuatorByName("obstacle_actuator", obstacle).get_controller_gains()
    assert gains.p == defaults.obstacle_position_gain_N_per_m
    assert gains.d == defaults.obstacle_velocity_gain_N_s_per_m


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("robot_mass_kg", 0.0, "robot_mass_kg"),
        ("max_force_N", -1.0, "max_force_N"),
        ("contact_stiffness_N_per_m", math.nan, "contact_stiffness_N_per_m"),
        ("robot_to_obstacle_stiffness_ratio", 0.0, "robot_to_obstacle"),
        ("contact_dissipation_s_per_m", -1e-3, "contact_dissipation_s_per_m"),
        ("contact_relaxation_time_s", -1.0, "contact_relaxation_time_s"),
        ("discrete_contact_approximation", "tamsi", "discrete_contact_approx"),
        ("plant_time_step_s", 0.0, "plant_time_step_s"),
        ("robot_initial_position_m", math.inf, "robot_initial_position_m"),
        ("obstacle_mass_kg", 0.0, "obstacle_mass_kg"),
        ("obstacle_path", (2.5, -1.0, 1.0, 0.0), "obstacle_path"),
        ("obstacle_position_gain_N_per_m", 0.0, "obstacle_position_gain"),
        ("obstacle_velocity_gain_N_s_per_m", -1.0, "obstacle_velocity_gain"),
        # x_O(0) = 2.5: starting 1.0 m deep is not a clean x contact.
        ("robot_initial_position_m", 3.5, "robot_initial_position_m"),
    ],
)
def test_config_validation(field, value, message):
    with pytest.raises(ValueError, match=message):
        SliderSceneConfig(**{field: value})


def test_config_is_frozen_and_path_matches_paper():
    config = SliderSceneConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.robot_mass_kg = 2.0  # type: ignore[misc]
    path = config.obstacle_path
    assert path == Sinusoid(offset_m=2.5, amplitude_m=-1.0, angular_frequency_rad_per_s=1.0)
    for time_s in (0.0, 0.3, 2.0, 4.0 * math.pi):
        assert path.position_m(time_s) == 2.5 - math.sin(time_s)
        assert path.velocity_m_per_s(time_s) == -math.cos(time_s)


def _desired_state(source, time_s):
    context = source.CreateDefaultContext()
    context.SetTime(time_s)
    return source.get_output_port().Eval(context)


def test_sinusoid_path_source_in_cpp_matches_the_python_source():
    # The slider's sinusoidal paths are driven by C++ systems (no Python call
    # per step); they must give ObstaclePathSource's one-step-ahead target.
    path = Sinusoid(offset_m=2.4, amplitude_m=-0.7, angular_frequency_rad_per_s=1.3, phase_rad=0.4)
    config = SliderSceneConfig(obstacle_path=path)
    builder = DiagramBuilder()
    scene = add_slider_scene(builder, config)
    builder.ExportInput(scene.robot_actuation_input_port)
    diagram = builder.Build()
    assert not isinstance(scene.obstacle_source, ObstaclePathSource)
    python_source = ObstaclePathSource(
        path, lookahead_s=config.plant_time_step_s, joint_reference_position_m=path.offset_m
    )
    root = diagram.CreateDefaultContext()
    for time_s in (0.0, 0.37, 1.0, 2.5, 7.9):
        root.SetTime(time_s)
        cpp = scene.obstacle_source.get_output_port().Eval(
            scene.obstacle_source.GetMyContextFromRoot(root)
        )
        np.testing.assert_allclose(cpp, _desired_state(python_source, time_s), atol=1e-12)


def test_any_other_path_uses_the_python_source():
    class Ramp:
        def position_m(self, time_s):
            return 2.5 - 0.1 * time_s

        def velocity_m_per_s(self, time_s):
            return -0.1

    builder = DiagramBuilder()
    scene = add_slider_scene(builder, SliderSceneConfig(), obstacle_path=Ramp())
    assert isinstance(scene.obstacle_source, ObstaclePathSource)
    np.testing.assert_allclose(
        _desired_state(scene.obstacle_source, 1.0), [-0.1 * (1.0 + 1e-3), -0.1], atol=1e-12
    )
