"""The arm scene: builds with both contact models, a human hand pushed into the held arm."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from msea_drake.core.iso15066 import body_region
from msea_drake.humans.parts import HumanPart
from msea_drake.scenes.arm.diagram import contact_force_on_body_N
from msea_drake.scenes.arm.world import (
    PANDA_HOME_POSITION_RAD,
    ArmScene,
    ArmSceneConfig,
    HumanPathConfig,
    add_arm_scene,
    energy_equivalent_contact_coefficient_N_per_m2,
    human_hydroelastic_modulus_Pa,
    make_arm_control_plant,
    quadratic_contact_peak_force_N,
)
from msea_drake.scenes.arm.world_config import ArmSceneSection

CONTACT_MODELS = ("hydroelastic_with_fallback", "point")
#: The hand reaches along -x at the height of the Panda's palm (home pose),
#: starting 2.3 cm from it; it touches at ~0.22 s at ~0.25 m/s.
PUSH_PATH = HumanPathConfig(
    hand_retracted_position_m=(0.45, 0.0, 0.55),
    hand_extended_position_m=(0.25, 0.0, 0.55),
    period_s=2.0,
)


def plant_config(contact_model: str) -> MultibodyPlantConfig:
    return MultibodyPlantConfig(
        time_step=1e-3,
        contact_model=contact_model,
        discrete_contact_approximation="lagged",
        use_sampled_output_ports=False,
    )


def build_held_arm(contact_model: str, path: HumanPathConfig = PUSH_PATH, add_extra=None):
    """The scene with the arm held at home by Drake's C++ InverseDynamicsController.

    ``add_extra(builder, scene)``, if given, adds more systems before the build.
    """
    builder = DiagramBuilder()
    scene = add_arm_scene(
        builder,
        ArmSceneConfig(plant=plant_config(contact_model), scene=ArmSceneSection(human_path=path)),
    )
    if add_extra is not None:
        add_extra(builder, scene)
    control = make_arm_control_plant()
    controller = builder.AddSystem(
        InverseDynamicsController(
            control.plant,
            kp=np.full(7, 400.0),
            ki=np.zeros(7),
            kd=np.full(7, 40.0),
            has_reference_acceleration=False,
        )
    )
    builder.Connect(scene.robot_state_output_port, controller.get_input_port_estimated_state())
    builder.Connect(controller.get_output_port_control(), scene.robot_actuation_input_port)
    target = builder.AddSystem(
        ConstantVectorSource(np.concatenate((PANDA_HOME_POSITION_RAD, np.zeros(7))))
    )
    builder.Connect(target.get_output_port(), controller.get_input_port_desired_state())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    scene.set_initial_state(simulator.get_mutable_context())
    simulator.Initialize()
    return scene, simulator


def evaluate(port, root_context) -> np.ndarray:
    return port.Eval(port.get_system().GetMyContextFromRoot(root_context))


def test_arm_scene_fields_are_the_scene_protocol():
    names = [field.name for field in dataclasses.fields(ArmScene)]
    assert names == [
        "plant",
        "scene_graph",
        "robot_model",
        "robot_actuation_input_port",
        "robot_state_output_port",
        "contact_results_output_port",
        "robot_geometry_ids",
        "obstacles",
        "sensor_broadphase_distance_m",
        "human_table_contact",
        "table_geometry_ids",
    ]


@pytest.mark.parametrize("contact_model", CONTACT_MODELS)
def test_scene_builds(contact_model):
    builder = DiagramBuilder()
    scene = add_arm_scene(builder, ArmSceneConfig(plant=plant_config(contact_model)))
    plant = scene.plant
    assert plant.is_finalized()
    assert plant.num_actuators(scene.robot_model) == 7
    assert scene.robot_actuation_input_port.size() == 7
    assert scene.robot_state_output_port.size() == 14
    assert len(scene.robot_geometry_ids) == 14
    assert [obstacle.name for obstacle in scene.obstacles] == ["human_hand", "human_forearm"]
    assert [obstacle.body_region for obstacle in scene.obstacles] == [
        body_region("hand"),
        body_region("forearm"),
    ]
    inspector = scene.scene_graph.model_inspector()
    for obstacle in scene.obstacles:
        assert obstacle.state_output_port.size() == 6
        assert obstacle.body.default_mass() == obstacle.body_region.effective_mass_kg
        (geometry_id,) = obstacle.geometry_ids
        properties = inspector.GetProperties(geometry_id, Role.kProximity)
        # Compliant: a modulus (the rigid robot has none).
        assert properties.HasProperty("hydroelastic", "hydroelastic_modulus")
        for robot_id in scene.robot_geometry_ids:
            assert not inspector.CollisionFiltered(geometry_id, robot_id)
    hand_id, forearm_id = (obstacle.geometry_ids[0] for obstacle in scene.obstacles)
    assert inspector.CollisionFiltered(hand_id, forearm_id)
    first, *others = scene.robot_geometry_ids
    for robot_id in scene.robot_geometry_ids:
        properties = inspector.GetProperties(robot_id, Role.kProximity)
        assert properties.HasProperty("hydroelastic", "resolution_hint")
        assert not properties.HasProperty("hydroelastic", "hydroelastic_modulus")
    assert all(inspector.CollisionFiltered(first, other) for other in others)
    builder.Build()


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"plant": plant_config("sap_only")}, "plant.contact_model"),
        (
            {"plant": MultibodyPlantConfig(time_step=1e-3, use_sampled_output_ports=True)},
            "plant.use_sampled_output_ports",
        ),
        ({"plant": MultibodyPlantConfig(time_step=0.0)}, "plant.time_step"),
        ({"robot_initial_position_rad": (0.0,) * 7}, "robot_initial_position_rad[3]"),
        ({"robot_initial_position_rad": (0.0,) * 6}, "robot_initial_position_rad"),
        ({"mesh_visuals": "dae"}, "mesh_visuals"),
        ({"scene": {"human_hold_stiffness_N_per_m": 0.0}}, "human_hold_stiffness_N_per_m"),
        ({"scene": {"friction_coefficient": -0.1}}, "friction_coefficient"),
        ({"robot_point_stiffness_N_per_m": 5e4}, "robot_point_stiffness_N_per_m"),
        ({"scene": {"table_size_m": (1.0, 1.0)}}, "table_size_m"),
    ],
)
def test_bad_scene_config_raises(kwargs, name):
    """A bad value raises naming it; the YAML ``scene`` values are ArmSceneSection's."""
    with pytest.raises(ValueError, match=name.replace("[", r"\[").replace("]", r"\]")):
        if "scene" in kwargs:
            kwargs = {"scene": ArmSceneSection(**kwargs["scene"])}
        ArmSceneConfig(**kwargs)


@pytest.mark.parametrize(
    "build, name",
    [
        (lambda: HumanPathConfig(period_s=0.1), "period_s"),
        (lambda: HumanPathConfig(hand_extended_position_m=(0.95, 0.0, 0.25)), "hand_extended"),
        (lambda: HumanPathConfig(hand_retracted_position_m=(1.0, math.nan, 0.0)), "retracted"),
        (lambda: HumanPart("a", "elbow", radius_m=0.03, length_m=0.1), "region"),
        (lambda: HumanPart("a", "hand", radius_m=0.0, length_m=0.1), "radius_m"),
    ],
)
def test_bad_human_config_raises(build, name):
    with pytest.raises(ValueError, match=name):
        build()


def test_modulus_calibration_is_energy_equivalent_at_the_force_limit():
    hand = body_region("hand")
    c = energy_equivalent_contact_coefficient_N_per_m2(hand)
    # F = c delta^2 stores F_T^2 / (2 k) at F = F_T.
    delta_m = math.sqrt(hand.transient_force_limit_N / c)
    stored_J = c * delta_m**3 / 3.0
    linear_J = hand.transient_force_limit_N**2 / (2.0 * hand.stiffness_N_per_m)
    assert stored_J == pytest.approx(linear_J, rel=1e-12)
    # So an impact that the linear ISO model puts at F_T peaks at F_T.
    mu_kg = 0.5
    speed = hand.transient_force_limit_N / math.sqrt(mu_kg * hand.stiffness_N_per_m)
    assert quadratic_contact_peak_force_N(speed, mu_kg, c) == pytest.approx(
        hand.transient_force_limit_N, rel=1e-12
    )
    modulus_Pa = human_hydroelastic_modulus_Pa(hand, 0.03, 0.04)
    assert modulus_Pa == pytest.approx(c / (math.pi * math.sqrt(0.04 / 0.03)), rel=1e-12)
    assert 1e5 < modulus_Pa < 1e8


def test_free_hand_follows_its_path_and_initial_velocity():
    path = HumanPathConfig(phase_rad=1.0)
    scene, simulator = build_held_arm("point", path)
    plant = scene.plant
    hand = scene.obstacles[0]
    context = simulator.get_context()
    state = evaluate(hand.state_output_port, context)
    np.testing.assert_allclose(state[:3], path.hand_position_m(0.0), atol=1e-12)
    np.testing.assert_allclose(state[3:], path.hand_velocity_m_per_s(0.0), atol=1e-12)
    simulator.AdvanceTo(0.5)
    state = evaluate(hand.state_output_port, context)
    # Soft hold (1e3 N/m, 0.6 kg, critically damped) with the path velocity
    # fed forward: the lag is a fraction of m a / k ~ 0.2 mm.
    np.testing.assert_allclose(state[:3], path.hand_position_m(0.5), atol=1e-3)
    pose = plant.EvalBodyPoseInWorld(plant.GetMyContextFromRoot(context), hand.body)
    np.testing.assert_allclose(pose.translation(), state[:3], atol=1e-12)
    forearm = evaluate(scene.obstacles[1].state_output_port, context)
    # The forearm keeps its place behind the hand along the reach axis (+x).
    np.testing.assert_allclose(forearm[1:3], state[1:3], atol=1e-3)
    assert forearm[0] - state[0] == pytest.approx(0.5 * (0.10 + 0.22) + 0.04, abs=1e-3)


@pytest.mark.parametrize("contact_model", CONTACT_MODELS)
def test_hand_pushed_into_the_held_arm_makes_contact(contact_model):
    scene, simulator = build_held_arm(contact_model)
    plant = scene.plant
    context = simulator.get_context()
    plant_context = plant.GetMyContextFromRoot(context)
    hand = scene.obstacles[0]
    generalized_port = plant.get_generalized_contact_forces_output_port(hand.model_instance)
    steps_in_contact = 0
    hydroelastic_steps = 0
    peak_N = 0.0
    worst_mismatch_N = 0.0
    for step in range(1, 401):
        simulator.AdvanceTo(step * 1e-3)
        results = scene.contact_results_output_port.Eval(plant_context)
        force = contact_force_on_body_N(scene, results, hand.body.index())
        # The prismatic joints are the world axes: the hand's generalized
        # contact force is the contact force on it.
        generalized = generalized_port.Eval(plant_context)
        worst_mismatch_N = max(worst_mismatch_N, float(np.abs(force - generalized).max()))
        if np.linalg.norm(force) > 0.0:
            steps_in_contact += 1
            peak_N = max(peak_N, float(np.linalg.norm(force)))
        if results.num_hydroelastic_contacts() > 0:
            hydroelastic_steps += 1
            if contact_model == "hydroelastic_with_fallback":
                assert results.num_point_pair_contacts() == 0  # not silently point
    assert steps_in_contact > 50
    assert worst_mismatch_N < 1e-9
    # A 0.25 m/s touch on a ~0.6 kg hand: tens of newtons, far below 280 N.
    assert 5.0 < peak_N < 150.0
    if contact_model == "point":
        assert hydroelastic_steps == 0
    else:
        assert hydroelastic_steps == steps_in_contact
    # The controller holds the arm. Its gains act through M(q), so the light
    # wrist is the softest joint (about 12 N m/rad): it yields by < 0.3 rad.
    q = plant.GetPositions(plant_context, scene.robot_model)
    assert np.abs(q - PANDA_HOME_POSITION_RAD).max() < 0.3


def test_range_sensor_closest_pairs_match_a_brute_force_search():
    """The sensor's ``closest_pairs`` row per obstacle: the smallest signed
    distance over all robot/obstacle geometry pairs, its witness points (the
    obstacle's from p_Ca - d n, checked against Drake's p_BCb), and the robot
    geometry with the point in its frame (what the arm's projection uses)."""
    from msea_drake.systems.range_sensor import (
        CLOSEST_PAIR_FIELDS,
        CLOSEST_PAIR_SIZE,
        add_range_sensor,
    )

    sensors = []
    scene, simulator = build_held_arm(
        "hydroelastic_with_fallback",
        add_extra=lambda builder, scene: sensors.append(
            add_range_sensor(builder, scene, sigma_m=0.0, sample_period_s=0.01)
        ),
    )
    (sensor,) = sensors
    context = simulator.get_mutable_context()
    index_of = {name: i for i, name in enumerate(CLOSEST_PAIR_FIELDS)}
    touched = False
    for time_s in (0.05, 0.2, 0.23, 0.26, 0.5):
        simulator.AdvanceTo(time_s)
        query = evaluate(scene.scene_graph.get_query_output_port(), context)
        rows = evaluate(sensor.GetOutputPort("closest_pairs"), context).reshape(
            -1, CLOSEST_PAIR_SIZE
        )
        for i, obstacle in enumerate(scene.obstacles):
            row = rows[i]
            pairs = [
                (query.ComputeSignedDistancePairClosestPoints(robot_id, obstacle_id), k)
                for k, robot_id in enumerate(scene.robot_geometry_ids)
                for obstacle_id in obstacle.geometry_ids
            ]
            best, best_k = min(pairs, key=lambda item: item[0].distance)
            touched = touched or best.distance < 0.0
            assert row[index_of["gap_m"]] == pytest.approx(best.distance, abs=1e-12)
            assert row[index_of["robot_geometry_index"]] == best_k
            robot_W = row[4:7]
            obstacle_W = row[7:10]
            np.testing.assert_allclose(
                obstacle_W, query.GetPoseInWorld(best.id_B) @ best.p_BCb, atol=1e-9
            )
            np.testing.assert_allclose(
                robot_W, query.GetPoseInWorld(best.id_A) @ best.p_ACa, atol=1e-12
            )
            geometry_id = scene.robot_geometry_ids[int(row[index_of["robot_geometry_index"]])]
            np.testing.assert_allclose(
                query.GetPoseInWorld(geometry_id) @ row[11:14], robot_W, atol=1e-12
            )
            np.testing.assert_allclose(row[1:4], -best.nhat_BA_W, atol=1e-12)
            for name, start in (
                ("contact_normal_W", 1),
                ("robot_witness_W", 4),
                ("obstacle_witness_W", 7),
            ):
                port = evaluate(sensor.GetOutputPort(name), context)
                np.testing.assert_array_equal(port[3 * i : 3 * i + 3], row[start : start + 3])
    assert touched, "the push must reach contact (a penetrating pair)"


def test_range_sensor_closest_pair_equals_a_full_scan_over_random_poses():
    """The exact closest pair and its robot geometry over random arm and hand
    poses, one sensor object across them (any speed-up of the search must
    keep this; a broadphase pruning measured slower and was dropped)."""
    from msea_drake.systems.range_sensor import CLOSEST_PAIR_SIZE, add_range_sensor

    builder = DiagramBuilder()
    scene = add_arm_scene(builder, ArmSceneConfig(plant=plant_config("point")))
    sensor = add_range_sensor(builder, scene, sigma_m=0.0, sample_period_s=0.01)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant = scene.plant
    plant_context = plant.GetMyContextFromRoot(context)
    rng = np.random.default_rng(7)
    home = np.array(PANDA_HOME_POSITION_RAD)
    switches = 0
    previous = None
    for _ in range(40):
        plant.SetPositions(plant_context, scene.robot_model, home + rng.uniform(-1.0, 1.0, 7))
        for obstacle in scene.obstacles:
            offset = plant.GetPositions(plant_context, obstacle.model_instance)
            plant.SetPositions(
                plant_context, obstacle.model_instance, offset + rng.uniform(-0.3, 0.3, 3)
            )
        query = evaluate(scene.scene_graph.get_query_output_port(), context)
        rows = evaluate(sensor.GetOutputPort("closest_pairs"), context).reshape(
            -1, CLOSEST_PAIR_SIZE
        )
        for i, obstacle in enumerate(scene.obstacles):
            scan = [
                (query.ComputeSignedDistancePairClosestPoints(robot_id, obstacle_id).distance, k)
                for k, robot_id in enumerate(scene.robot_geometry_ids)
                for obstacle_id in obstacle.geometry_ids
            ]
            distance, k = min(scan)
            assert rows[i, 0] == distance
            assert rows[i, 10] == k
        switches += previous is not None and rows[0, 10] != previous
        previous = rows[0, 10]
    # The closest robot geometry changed often: not one pair's answer.
    assert switches >= 10


def test_range_sensor_association_follows_the_closest_pair_between_samples():
    """With an association period the ranges stay exact, and the geometry
    outputs follow the pair a full search chose at the last sample: its gap
    is exactly that pair's, never below the true minimum."""
    from msea_drake.systems.range_sensor import CLOSEST_PAIR_SIZE, RangeSensor, add_range_sensor

    sensors = []

    def add_sensors(builder, scene):
        for name, period_s in (("tracked", 0.01), ("exact", None)):
            sensors.append(
                add_range_sensor(
                    builder,
                    scene,
                    sigma_m=0.0,
                    sample_period_s=0.01,
                    name=name,
                    association_period_s=period_s,
                )
            )
        # Within 10 m "near": it must search every pair at every tick.
        sensors.append(
            builder.AddNamedSystem(
                "near",
                RangeSensor(
                    scene.robot_geometry_ids,
                    [obstacle.geometry_ids for obstacle in scene.obstacles],
                    association_period_s=0.01,
                    exact_within_m=10.0,
                ),
            )
        )
        builder.Connect(
            scene.scene_graph.get_query_output_port(), sensors[-1].get_geometry_query_input_port()
        )

    scene, simulator = build_held_arm("hydroelastic_with_fallback", add_extra=add_sensors)
    tracked, exact, near = sensors
    context = simulator.get_mutable_context()
    ticks = differ = 0
    for step in range(1, 400):
        simulator.AdvanceTo(step * 1e-3)
        ticks += 1
        rows = evaluate(tracked.GetOutputPort("closest_pairs"), context).reshape(
            -1, CLOSEST_PAIR_SIZE
        )
        exact_rows = evaluate(exact.GetOutputPort("closest_pairs"), context).reshape(
            -1, CLOSEST_PAIR_SIZE
        )
        tracked_context = tracked.GetMyContextFromRoot(context)
        np.testing.assert_array_equal(
            evaluate(near.GetOutputPort("closest_pairs"), context), exact_rows.ravel()
        )
        for i in range(len(scene.obstacles)):
            # The ranges (noise-free here) are the full search's.
            assert tracked.true_gap_m(tracked_context, i) == exact_rows[i, 0]
            assert rows[i, 0] >= exact_rows[i, 0] - 1e-12
            if rows[i, 10] != exact_rows[i, 10]:
                differ += 1
            else:
                np.testing.assert_array_equal(rows[i], exact_rows[i])
    # The association lags the closest pair for at most a sample period
    # after a change; over the push it is almost always the same pair.
    assert differ <= 0.1 * ticks * len(scene.obstacles)


def test_range_sensor_refuses_a_bad_association_period():
    from msea_drake.systems.range_sensor import RangeSensor

    builder = DiagramBuilder()
    scene = add_arm_scene(builder, ArmSceneConfig(plant=plant_config("point")))
    ids = [obstacle.geometry_ids for obstacle in scene.obstacles]
    for bad in (0.0, -0.01, math.nan):
        with pytest.raises(ValueError, match="association_period_s"):
            RangeSensor(scene.robot_geometry_ids, ids, association_period_s=bad)
    with pytest.raises(ValueError, match="exact_within_m"):
        RangeSensor(scene.robot_geometry_ids, ids, association_period_s=0.01, exact_within_m=-1.0)


def test_the_arm_stack_associates_at_the_sensor_period_unless_told_every_tick():
    from msea_drake.diagrams.msea_stack import association_period_s
    from msea_drake.scenes.arm.diagram import build_arm_diagram
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    scenario = load_arm_scenario()
    assert association_period_s(scenario.stack_config()) == scenario.estimator.sample_period_s
    every_tick = scenario.with_values({"sensor.closest_pair_search": "every_tick"})
    assert association_period_s(every_tick.stack_config()) is None
    for chosen, events in ((scenario, 1), (every_tick, 0)):
        sensor = build_arm_diagram(chosen, "MSEA").stack.sensor
        assert sensor.num_discrete_state_groups() == events
