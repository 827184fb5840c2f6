"""The arm's pieces without a long simulation: contact math, projection, scenario, torque law."""

import math

import numpy as np
import pytest
from pydrake.geometry import HydroelasticContactRepresentation
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder

from msea_drake.core.contact import (
    energy_equivalent_stiffness_N_per_m,
    hydroelastic_contact_coefficient_N_per_m2,
    linear_impact_peak_force_N,
    quadratic_impact_peak_force_N,
    reduced_mass_kg,
    surface_curvature_tensor_per_m,
)
from msea_drake.core.projection import ContactAxisProjector, project_axes
from msea_drake.scenes.arm.diagram import (
    build_arm_diagram,
    closest_contact_pair,
    scene_config,
    tcp_inverse_kinematics,
)
from msea_drake.scenes.arm.scenario import (
    ArmScenario,
    CartesianReference,
    TaskImpedanceConfig,
    arm_scenario_from_yaml,
    load_arm_scenario,
)
from msea_drake.scenes.arm.world import add_arm_scene, make_arm_control_plant
from msea_drake.scenes.slider.scenario import ScenarioError
from msea_drake.systems.range_sensor import CLOSEST_PAIR_SIZE

# ------------------------------------------------------------- contact math


def test_crossed_cylinders_and_cylinder_on_sphere_closed_forms():
    E, r, R = 1e6, 0.04, 0.03
    for angle in (math.pi / 2, math.pi / 3):
        axis = np.array([math.cos(angle), math.sin(angle), 0.0])
        tensor = surface_curvature_tensor_per_m([0, 0, 1], r, axis) + (
            surface_curvature_tensor_per_m([0, 0, -1], R, [1, 0, 0])
        )
        expected = math.pi * E * math.sqrt(r / R) / math.sin(angle)
        assert hydroelastic_contact_coefficient_N_per_m2(E, R, tensor) == pytest.approx(
            expected, rel=1e-12
        )
    # A rigid cylinder (r) across a compliant sphere cap (R).
    tensor = surface_curvature_tensor_per_m([0, 1, 0], r, [0, 0, 1]) + (
        surface_curvature_tensor_per_m([0, 1, 0], R)
    )
    expected = math.pi * E / math.sqrt(1.0 + R / r)
    assert hydroelastic_contact_coefficient_N_per_m2(E, R, tensor) == pytest.approx(
        expected, rel=1e-12
    )
    # Parallel cylinders touch along a line: not a quadratic contact.
    tensor = surface_curvature_tensor_per_m([0, 0, 1], r, [1, 0, 0]) + (
        surface_curvature_tensor_per_m([0, 0, -1], R, [1, 0, 0])
    )
    assert hydroelastic_contact_coefficient_N_per_m2(E, R, tensor) == math.inf


def test_energy_equivalent_stiffness_turns_the_iso_formula_into_the_quadratic_peak():
    mu = reduced_mass_kg(1.5, 0.6)
    assert mu == pytest.approx(1.5 * 0.6 / 2.1)
    for speed in (0.1, 0.3, 1.0):
        c = 3e6
        k = energy_equivalent_stiffness_N_per_m(speed, mu, c)
        peak = quadratic_impact_peak_force_N(speed, mu, c)
        assert linear_impact_peak_force_N(speed, mu, k) == pytest.approx(peak, rel=1e-12)
        # At the peak the quadratic contact stores the impact energy.
        depth = math.sqrt(peak / c)
        assert c * depth**3 / 3.0 == pytest.approx(0.5 * mu * speed**2, rel=1e-12)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: reduced_mass_kg(0.0, 1.0), "robot_mass_kg"),
        (lambda: linear_impact_peak_force_N(-1.0, 1.0, 1.0), "closing_speed_m_per_s"),
        (lambda: quadratic_impact_peak_force_N(1.0, 1.0, 0.0), "coefficient_N_per_m2"),
        (lambda: energy_equivalent_stiffness_N_per_m(0.0, 1.0, 1.0), "closing_speed_m_per_s"),
        (lambda: surface_curvature_tensor_per_m([0, 0, 1], 0.0), "radius_m"),
        (
            lambda: hydroelastic_contact_coefficient_N_per_m2(1e6, 0.03, np.full((3, 3), np.nan)),
            "curvature_tensor_per_m",
        ),
    ],
)
def test_contact_math_refuses_bad_input(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def _surface_force_N(query) -> float:
    """|sum of p A n| over the hydroelastic contact polygons (the solver's quadrature)."""
    total = np.zeros(3)
    for surface in query.ComputeContactSurfaces(HydroelasticContactRepresentation.kPolygon):
        mesh = surface.poly_mesh_W()
        field = surface.poly_e_MN()
        for face in range(mesh.num_faces()):
            pressure = field.EvaluateCartesian(face, mesh.element_centroid(face))
            total += mesh.area(face) * pressure * mesh.face_normal(face)
    return float(np.linalg.norm(total))


@pytest.mark.parametrize(
    "hints, tolerance",
    [
        # The scenario's meshes: the smooth law within 15 % from 2 mm on
        # (measured +2 to +9 % here; with a 5 mm human mesh +9 to +13 %, -8
        # to +7 % at IC's strike pose: the facets' orientation). An impact
        # peak goes as c^(1/3): +-5 %.
        ((0.005, 0.01), 0.15),
        ((0.005, 0.005), 0.15),
        # The scene's first, coarse hints: a 2 cm capsule meshed with ~6 edges
        # around lies up to 2.7 mm inside its smooth surface: far too soft.
        ((0.02, 0.01), None),
    ],
)
def test_hydroelastic_finger_on_hand_follows_the_quadratic_law(hints, tolerance):
    """The finger's cap pressed into the hand's cap, geometry only (no dynamics)."""
    scenario = load_arm_scenario()
    config = scene_config(scenario)
    import dataclasses

    config = dataclasses.replace(
        config,
        scene=dataclasses.replace(
            config.scene, robot_resolution_hint_m=hints[0], human_resolution_hint_m=hints[1]
        ),
    )
    hand_part = config.scene.parts[0]
    builder = DiagramBuilder()
    arm = add_arm_scene(builder, config)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant = arm.plant
    plant_context = plant.GetMyContextFromRoot(context)
    hand = arm.obstacles[0]
    query_port = arm.scene_graph.get_query_output_port()
    scene_graph_context = arm.scene_graph.GetMyContextFromRoot(context)
    # The robot at q(0) (TCP at y = -0.2 m); the hand's fingertip cap in
    # front of the finger along +y, at the finger cap's height.
    finger = plant.GetBodyByName("panda_hand").EvalPoseInWorld(plant_context)
    finger_cap_W = finger.translation() + finger.rotation().col(2) * 0.085
    reach = np.array([0.0, -1.0, 0.0])
    hand_offset = 0.5 * hand_part.length_m + hand_part.radius_m
    reference = plant.GetPositions(plant_context, hand.model_instance)
    centre_now = plant.EvalBodyPoseInWorld(plant_context, hand.body).translation()
    ratios = []
    for depth_m in (0.002, 0.003, 0.004):
        target = finger_cap_W - reach * (hand_offset + 0.02 - depth_m)
        plant.SetPositions(plant_context, hand.model_instance, reference + target - centre_now)
        query = query_port.Eval(scene_graph_context)
        pair = closest_contact_pair_of(arm, query)
        tensor = surface_curvature_tensor_per_m(pair[1], 0.02) + surface_curvature_tensor_per_m(
            pair[1], hand_part.radius_m
        )
        modulus = _modulus(arm, hand)
        c = hydroelastic_contact_coefficient_N_per_m2(modulus, hand_part.radius_m, tensor)
        ratios.append(_surface_force_N(query) / (c * (-pair[0]) ** 2))
    if tolerance is None:
        assert max(ratios) < 0.6
    else:
        for ratio in ratios:
            assert abs(ratio - 1.0) <= tolerance, ratios


def closest_contact_pair_of(arm, query):
    """(signed distance, normal) of the finger and the hand."""
    inspector = query.inspector()
    finger_ids = [
        geometry_id
        for geometry_id in arm.robot_geometry_ids
        if "fingers" in inspector.GetName(geometry_id)
    ]
    (hand_id,) = arm.obstacles[0].geometry_ids
    pairs = [query.ComputeSignedDistancePairClosestPoints(fid, hand_id) for fid in finger_ids]
    best = min(pairs, key=lambda pair: pair.distance)
    return best.distance, -np.asarray(best.nhat_BA_W)


def _modulus(arm, obstacle):
    from pydrake.geometry import Role

    inspector = arm.scene_graph.model_inspector()
    properties = inspector.GetProperties(obstacle.geometry_ids[0], Role.kProximity)
    return properties.GetProperty("hydroelastic", "hydroelastic_modulus")


# --------------------------------------------------------------- projection


def test_project_axes_matches_project_axis_by_axis():
    rng = np.random.default_rng(3)
    n = 7
    A = rng.normal(size=(n, n))
    M = A @ A.T + n * np.eye(n)
    v = rng.normal(size=n)
    J_E = rng.normal(size=(6, n))
    J_C = rng.normal(size=(2, 3, n))
    axes = rng.normal(size=(2, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    tau0 = rng.normal(size=n)
    projector = ContactAxisProjector(np.full(n, 50.0))
    many = project_axes(projector, J_C, J_E, M, v, axes, tau0)
    for i in range(2):
        one = projector.project(J_C[i], J_E, M, v, axes[i], tau0)
        assert many.effective_masses_kg[i] == pytest.approx(one.effective_mass_kg, rel=1e-10)
        assert many.max_forces_N[i] == pytest.approx(one.max_force_N, rel=1e-12)
        assert many.velocities_m_per_s[i] == pytest.approx(one.velocity_m_per_s, rel=1e-12)
        np.testing.assert_allclose(many.axis_jacobians[i], one.axis_jacobian, rtol=1e-12)
        np.testing.assert_allclose(
            many.null_space_torque_N_m, one.null_space_torque_N_m, rtol=1e-9, atol=1e-12
        )
    # A non-finite Jacobian: the safe side on every axis.
    J_C[1, 0, 0] = np.nan
    bad = project_axes(projector, J_C, J_E, M, v, axes, tau0)
    assert np.all(bad.effective_masses_kg == projector.max_effective_mass_kg)
    assert np.all(bad.velocities_m_per_s == 0.0)
    assert np.isfinite(bad.max_forces_N).all()
    assert not bad.null_space_torque_N_m.any()


# ----------------------------------------------------------------- scenario


def test_packaged_arm_scenario_loads_and_round_trips_values():
    scenario = load_arm_scenario()
    assert isinstance(scenario, ArmScenario)
    assert scenario.scene.contact_model == "hydroelastic_with_fallback"
    # The sweep crosses the hand's path at 0.63 m/s: within 0.25-1 m/s.
    speed = float(np.linalg.norm(scenario.reference.velocity_m_per_s(0.5)))
    assert speed == pytest.approx(0.2 * math.pi, rel=1e-9)
    changed = scenario.with_values({"scene.contact_model": "point", "seed": 4})
    assert changed.scene.contact_model == "point" and changed.seed == 4
    stack = scenario.stack_config()
    assert stack.robot.control_period_s == scenario.robot.control_period_s
    # One bubble model for every body part (the stack repeats it per obstacle).
    assert stack.bubbles == (scenario.obstacle.bubble,)
    assert len(stack.obstacle_metrics(2)) == 2


@pytest.mark.parametrize(
    "text, key",
    [
        ("scene: {contact_model: sap_only}", "scene.contact_model"),
        ("task: {stiffness_N_per_m: -1.0}", "task.stiffness_N_per_m"),
        ("reference: {amplitude_m: [0.0, 2.0, 0.0]}", "reference.amplitude_m[1]"),
        ("colour: blue", "colour"),
        ("task: {orthogonal_law: magic}", "task.orthogonal_law"),
    ],
)
def test_bad_arm_scenario_values_name_their_key(text, key):
    with pytest.raises(ScenarioError) as error:
        arm_scenario_from_yaml(text)
    assert error.value.key == key


def test_unreachable_reference_is_refused():
    control = make_arm_control_plant()
    with pytest.raises(ValueError, match="position_m"):
        tcp_inverse_kinematics(control, (2.0, 0.0, 0.3), (math.pi, 0.0, 0.0))
    scenario = load_arm_scenario()
    q = tcp_inverse_kinematics(
        control, scenario.reference.position_m(0.0), scenario.reference.orientation_rpy_rad
    )
    context = control.plant.CreateDefaultContext()
    control.plant.SetPositions(context, q)
    np.testing.assert_allclose(
        control.tcp_frame.CalcPoseInWorld(context).translation(),
        scenario.reference.position_m(0.0),
        atol=1e-8,
    )


def test_reference_and_task_configs_validate():
    with pytest.raises(ValueError, match="center_m"):
        CartesianReference(center_m=(0.0, 0.0))
    with pytest.raises(ValueError, match="damping_N_s_per_m"):
        TaskImpedanceConfig(damping_N_s_per_m=-1.0)


# ---------------------------------------------------------- the torque law


@pytest.mark.parametrize("controller", ["IC", "MSEA"])
def test_along_u_the_arm_obeys_the_laws_own_model(controller):
    """J_u M^-1 (tau - gravity/bias compensation) = F_u / m_u at the critical axis."""
    scenario = load_arm_scenario()
    built = build_arm_diagram(scenario, controller)
    context = built.diagram.CreateDefaultContext()
    built.scene.set_initial_state(context)
    # A moment into the run: state away from the reference (hand far).
    plant = built.scene.plant
    plant_context = plant.GetMyContextFromRoot(context)
    q = plant.GetPositions(plant_context, built.scene.robot_model)
    plant.SetPositions(plant_context, built.scene.robot_model, q + 0.05)
    plant.SetVelocities(plant_context, built.scene.robot_model, np.linspace(-0.3, 0.3, 7))
    task = built.scene.task
    task_context = task.GetMyContextFromRoot(context)
    torque = task.GetOutputPort("actuation").Eval(task_context)
    force_u = built.stack.controller.GetOutputPort("force_N").Eval(
        built.stack.controller.GetMyContextFromRoot(context)
    )[0]
    critical = int(
        built.stack.fsm.GetOutputPort("decision").Eval(
            built.stack.fsm.GetMyContextFromRoot(context)
        )[1]
    )
    assert np.abs(torque).max() < 87.0  # no clamping in this check
    # The model, evaluated here independently of the controller: M, C v -
    # tau_g, and J_u at the sensor's closest point (its body from the
    # geometry, the point from the witness in world).
    control = make_arm_control_plant()
    model_context = control.plant.CreateDefaultContext()
    control.plant.SetPositionsAndVelocities(
        model_context, plant.GetPositionsAndVelocities(plant_context, built.scene.robot_model)
    )
    mass_matrix = control.plant.CalcMassMatrix(model_context)
    compensation = control.plant.CalcBiasTerm(
        model_context
    ) - control.plant.CalcGravityGeneralizedForces(model_context)
    sensor = built.stack.sensor
    row = sensor.GetOutputPort("closest_pairs").Eval(sensor.GetMyContextFromRoot(context))
    row = row[CLOSEST_PAIR_SIZE * critical : CLOSEST_PAIR_SIZE * (critical + 1)]
    u = row[1:4]
    inspector = built.scene.scene_graph.model_inspector()
    geometry_id = built.scene.robot_geometry_ids[int(row[10])]
    body_name = plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id)).name()
    body = control.plant.GetBodyByName(body_name)
    p_B = body.EvalPoseInWorld(model_context).inverse() @ row[4:7]
    J_C = control.plant.CalcJacobianTranslationalVelocity(
        model_context,
        JacobianWrtVariable.kV,
        body.body_frame(),
        p_B,
        control.plant.world_frame(),
        control.plant.world_frame(),
    )
    J_u = u @ J_C
    mobility = np.linalg.solve(mass_matrix, J_u)  # M^-1 J_u^T
    mass_u = 1.0 / float(J_u @ mobility)
    acceleration = mobility @ (torque - compensation)
    assert acceleration == pytest.approx(force_u / mass_u, rel=1e-8, abs=1e-9)
    pair = closest_contact_pair(built, plant.GetPositionsAndVelocities(plant_context), critical)
    np.testing.assert_allclose(u, pair.normal_W, atol=1e-9)


# ------------------------------------------------- non-finite state (faults)

# Runs in a child interpreter: before the fix, Drake's failed AllFinite
# assertion in SetPositionsAndVelocities arrived as SystemExit and ended the
# process, which must not take pytest down with it.
_FAULT_SCRIPT = """
import json
import numpy as np
from msea_drake.scenes.arm.scenario import load_arm_scenario
from msea_drake.scenes.arm.diagram import build_arm_diagram

built = build_arm_diagram(load_arm_scenario(), "MSEA")
context = built.diagram.CreateDefaultContext()
built.scene.set_initial_state(context)
task = built.scene.task
task_context = task.GetMyContextFromRoot(context)
x0 = task.GetInputPort("robot_state").Eval(task_context).copy()
reference0 = task.GetInputPort("reference").Eval(task_context).copy()
force0 = task.GetInputPort("axis_force_N").Eval(task_context).copy()
n = x0.size // 2
control = built.scene.task._control.plant
model_context = control.CreateDefaultContext()
control.SetPositions(model_context, x0[:n])
gravity_only = -control.CalcGravityGeneralizedForces(model_context)
outputs = [task.get_output_port(i) for i in range(task.num_output_ports())]
results = {}
for case in ("q_nan", "v_inf", "reference_nan", "force_nan"):
    local = task.CreateDefaultContext()
    local.SetTimeStateAndParametersFrom(task_context)
    for index in range(task.num_input_ports()):
        port = task.get_input_port(index)
        port.FixValue(local, port.Eval(task_context))
    x = x0.copy()
    reference = reference0.copy()
    if case == "q_nan":
        x[0] = np.nan
    elif case == "v_inf":
        x[n + 1] = np.inf
    elif case == "reference_nan":
        reference[2] = np.nan
    else:
        task.GetInputPort("axis_force_N").FixValue(local, [np.nan])
    task.GetInputPort("robot_state").FixValue(local, x)
    task.GetInputPort("reference").FixValue(local, reference)
    # The reproduction: before the fix this call ended the process.
    torque = task.GetOutputPort("actuation").Eval(local)
    finite = all(bool(np.isfinite(port.Eval(local)).all()) for port in outputs)
    fault = task.GetOutputPort("fault").Eval(local)[0]
    # One tick's update latches the flag; a finite state afterwards runs the
    # law again but keeps the flag.
    local.SetDiscreteState(task.EvalUniquePeriodicDiscreteUpdate(local))
    task.GetInputPort("robot_state").FixValue(local, x0)
    task.GetInputPort("reference").FixValue(local, reference0)
    task.GetInputPort("axis_force_N").FixValue(local, force0)
    results[case] = {
        "torque": torque.tolist(),
        "finite": finite,
        "fault": fault,
        "latched": task.GetOutputPort("fault").Eval(local)[0],
        "resumed": task.GetOutputPort("actuation").Eval(local).tolist(),
    }
results["fault_before"] = task.GetOutputPort("fault").Eval(task_context).tolist()
results["gravity_only"] = gravity_only.tolist()
results["law"] = task.GetOutputPort("actuation").Eval(task_context).tolist()
print(json.dumps(results))
"""


@pytest.fixture(scope="module")
def fault_results():
    import json
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-c", _FAULT_SCRIPT],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, f"the process ended ({result.returncode}): {result.stderr}"
    return json.loads(result.stdout.splitlines()[-1])


def test_non_finite_position_commands_zero_torque_and_latches_the_fault(fault_results):
    case = fault_results["q_nan"]
    assert fault_results["fault_before"] == [0.0]
    assert case["finite"]
    # tau_g(q) needs q: with a NaN joint angle the only safe torque is zero.
    assert case["torque"] == [0.0] * 7
    assert case["fault"] == 1.0
    assert case["latched"] == 1.0


@pytest.mark.parametrize("name", ["v_inf", "reference_nan", "force_nan"])
def test_non_finite_velocity_or_command_gives_gravity_compensation_only(fault_results, name):
    case = fault_results[name]
    assert case["finite"]
    np.testing.assert_allclose(case["torque"], fault_results["gravity_only"], atol=1e-9)
    assert case["fault"] == 1.0
    assert case["latched"] == 1.0
    # Only the flag latches: with finite inputs the law's torque is back.
    np.testing.assert_allclose(case["resumed"], fault_results["law"], atol=1e-9)


# ------------------------------------------------------- controller names


def test_controller_lists_derive_from_the_one_canonical_tuple():
    from msea_drake.controllers.registry import CONTROLLER_NAMES
    from msea_drake.scenes.arm.scenario import ARM_CONTROLLER_NAMES, ARM_DEFAULT_CONTROLLERS
    from msea_drake.scenes.slider.scenario import CONTROLLER_FACTORIES
    from msea_drake.scenes.slider.scenario import CONTROLLER_NAMES as SCENARIO_NAMES

    assert tuple(CONTROLLER_FACTORIES) == CONTROLLER_NAMES
    # The slider's list: the canonical order, PFL left out (no body region).
    assert SCENARIO_NAMES == tuple(name for name in CONTROLLER_NAMES if name != "PFL")
    # The arm runs all five; without --controllers the paper's three.
    assert ARM_CONTROLLER_NAMES is CONTROLLER_NAMES
    assert CONTROLLER_NAMES == ("IC", "SEA", "SSM", "PFL", "MSEA")
    assert ARM_DEFAULT_CONTROLLERS == ("IC", "SEA", "MSEA")


def test_arm_viewer_switches_through_the_arms_controllers():
    from msea_drake.scenes.arm.scenario import ARM_CONTROLLER_NAMES
    from msea_drake.scenes.arm.viewer import ArmLiveViewer, next_controller

    assert next_controller("IC") == "SEA"
    assert next_controller("SEA") == "SSM"
    assert next_controller("PFL") == "MSEA"
    assert next_controller("MSEA") == "IC"
    name, seen = "IC", []
    for _ in range(2 * len(ARM_CONTROLLER_NAMES)):
        seen.append(name)
        name = next_controller(name)
    assert set(seen) == set(ARM_CONTROLLER_NAMES)
    with pytest.raises(ValueError, match="controller"):
        ArmLiveViewer(load_arm_scenario(), "XYZ", meshcat=object())
