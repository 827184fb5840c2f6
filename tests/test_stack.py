"""The MSEA stack on the slider scene: one tick per step, contact models, N obstacles."""

import math

import numpy as np
import pytest
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from test_paper_scenario import ENERGY_ROUNDING_J, stage3_energy_J

from msea_drake.core.sinusoid import Sinusoid
from msea_drake.metrics import run_metrics
from msea_drake.scenes.slider.diagram import build_slider_diagram, simulate
from msea_drake.scenes.slider.scenario import ObstacleConfig


@pytest.mark.parametrize("controller_name", ["IC", "MSEA"])
def test_exactly_one_controller_tick_per_plant_step(paper_scenario, controller_name):
    """The law runs once per control period: the plant, the loggers and the
    update share the cached tick (no second evaluation per step)."""
    duration_s = 1.0
    built = build_slider_diagram(paper_scenario, controller_name)
    simulate(built, duration_s=duration_s)
    steps = round(duration_s / paper_scenario.robot.control_period_s)
    # Ticks at t = 0, T_R, ..., T (the logger's final publish reads one more).
    assert steps <= built.controller.num_ticks_computed <= steps + 2


@pytest.mark.slow
def test_hydroelastic_slider_contact_force_is_E_A_over_h(paper_scenario):
    """A compliant hydroelastic obstacle pressed by a rigid flat face: the
    steady force is E A / h times the penetration (Drake's pressure field
    E delta / h over the face area A); with E derived from k_m the run
    resembles the point-contact one."""
    scenario = paper_scenario.with_values({"contact.contact_model": "hydroelastic"})
    built = build_slider_diagram(scenario, "IC")
    assert built.scene.hydroelastic_modulus_Pa == pytest.approx(200.0)  # 100 N/m * 0.5 m / 0.25
    log = simulate(built, duration_s=3.0)
    penetration_m = log.robot_position_m - log.obstacle_position_m
    # F_I is the implicit force of the step about to be taken (penetration at
    # its end), so while the penetration changes by up to v T_R = 3 mm a step
    # the comparison is checked where the penetration is at least 5 cm.
    deep = penetration_m > 0.05
    assert deep.sum() > 500
    k_eff = 200.0 * 0.25 / 0.5  # E A / h
    # The one-step lead is v T_R / delta <= 1.5 m/s * 1 ms / 5 cm = 3 %
    # (measured max 3.0 %, median well below 1 %).
    np.testing.assert_allclose(
        -log.interaction_force_N[deep], k_eff * penetration_m[deep], rtol=0.035
    )
    ratio = -log.interaction_force_N[deep] / penetration_m[deep]
    assert np.median(ratio) == pytest.approx(k_eff, rel=0.01)
    point = run_metrics(
        simulate(build_slider_diagram(paper_scenario, "IC"), duration_s=3.0),
        paper_scenario.robot.control_period_s,
    )
    hydro = run_metrics(log, scenario.robot.control_period_s)
    assert hydro["peak_interaction_force_N"] == pytest.approx(
        point["peak_interaction_force_N"], rel=0.05
    )


@pytest.mark.slow
def test_two_obstacles_the_critical_one_drives_the_stages(paper_scenario):
    """A second, static obstacle at 1.2 m is nearer than the paper's moving
    one (>= 1.5 m): the FSM's critical obstacle is the static one, the robot
    meets it and MSEA keeps the Stage III energy limit."""
    static = ObstacleConfig(path=Sinusoid(offset_m=1.2, amplitude_m=0.0))
    scenario = paper_scenario.with_values({"extra_obstacles": (static,), "duration_s": 3.0})
    built = build_slider_diagram(scenario, "MSEA")
    assert built.fsm.num_obstacles == 2
    assert built.stack.sensor.num_obstacles == 2
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    built.scene.set_initial_state(context)
    built.diagram.SetRandomContext(context, RandomGenerator(int(scenario.seed)))
    simulator.AdvanceTo(1.0)
    critical = built.fsm.GetOutputPort("critical_obstacle").Eval(
        built.fsm.GetMyContextFromRoot(context)
    )[0]
    assert critical == 1
    log = simulate(built)
    # Stopped by the static obstacle: the penetration stays below
    # sqrt(2 E_SAFE / k_m) = 0.141 m, a contact spring holding all of E_SAFE
    # (measured: 0.065 m), plus 1 cm for the sampled log.
    safe_energy_J = scenario.msea.safe_energy_J
    k_m = scenario.contact.stiffness_N_per_m
    penetration_m = log.robot_position_m.max() - 1.2
    assert 0.0 < penetration_m < math.sqrt(2.0 * safe_energy_J / k_m) + 0.01
    stage = log.telemetry["applied_stage"]
    assert 3 in stage
    # E_tot recomputed from the log (the critical axis is +x, as x_V's).
    energy = stage3_energy_J(log, scenario.robot.mass_kg)
    assert energy.size > 100
    assert energy.max() <= safe_energy_J + ENERGY_ROUNDING_J
    assert all(math.isfinite(v) for v in log.interaction_force_N)


class _RecordingMeshcat:
    """Keeps the last value of every SetProperty (enough for the bubbles)."""

    def __init__(self):
        self.paths = set()
        self.last = {}

    def SetObject(self, path, shape, rgba):
        self.paths.add(path)

    def SetTransform(self, path, transform, time_in_recording=None):
        pass

    def SetProperty(self, path, prop, value, time_in_recording=None):
        self.last[(path, prop)] = value

    def HasPath(self, path):
        return path in self.paths


def test_stack_bubble_visualizer_draws_the_critical_obstacle(paper_scenario):
    """Any scene: the bubbles come from the sensor's witness points and normal
    of the FSM's critical obstacle (here the nearer, static second one)."""
    from pydrake.systems.framework import DiagramBuilder

    from msea_drake.diagrams.msea_stack import add_msea_stack
    from msea_drake.diagrams.visualization import add_stack_bubble_visualizer
    from msea_drake.scenes.slider.diagram import scene_config
    from msea_drake.scenes.slider.world import add_slider_scene
    from msea_drake.systems.bubble_visualizer import BubbleVisualizerParams
    from msea_drake.systems.stage_fsm import METRIC_FIELDS

    static = ObstacleConfig(path=Sinusoid(offset_m=1.2, amplitude_m=0.0))
    scenario = paper_scenario.with_values({"extra_obstacles": (static,)})
    builder = DiagramBuilder()
    scene = add_slider_scene(builder, scene_config(scenario))
    stack = add_msea_stack(builder, scene, scenario.stack_config(), "MSEA")
    meshcat = _RecordingMeshcat()
    bubbles = add_stack_bubble_visualizer(
        builder, scene, stack, meshcat, BubbleVisualizerParams(legend_origin_m=None)
    )
    assert bubbles.num_obstacles == 2
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    scene.set_initial_state(context)
    # Seeded as every run is (diagrams/run.py): a default Context takes each
    # RandomSource's seed from a process-wide counter, so the sensor noise,
    # and with it d_R, would depend on what the process built before.
    diagram.SetRandomContext(context, RandomGenerator(int(scenario.seed)))
    simulator.AdvanceTo(0.05)
    diagram.ForcedPublish(context)

    def value(system, port):
        return system.GetOutputPort(port).Eval(system.GetMyContextFromRoot(context))

    assert value(stack.fsm, "critical_obstacle")[0] == 1
    obstacle_W = value(stack.sensor, "obstacle_witness_W")[3:6]
    robot_W = value(stack.sensor, "robot_witness_W")[3:6]
    metric = value(stack.fsm, "safety_metric")
    d_O = metric[METRIC_FIELDS.index("obstacle_bubble_m")]
    d_R = metric[METRIC_FIELDS.index("braking_distance_m")]
    assert obstacle_W[0] == pytest.approx(1.2, abs=1e-9)  # the static obstacle's face
    np.testing.assert_allclose(
        meshcat.last[("/msea/obstacle_bubble", "position")],
        obstacle_W - np.array([0.5 * d_O, 0.0, 0.0]),
    )
    np.testing.assert_allclose(
        meshcat.last[("/msea/robot_bubble", "position")], robot_W + np.array([0.5 * d_R, 0.0, 0.0])
    )
