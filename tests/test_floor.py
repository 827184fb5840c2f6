"""The Python floor of the speed benchmarks mirrors each system's interface."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from msea_drake.diagrams.floor import FloorSystem
from msea_drake.scenes.slider.diagram import build_slider_diagram
from msea_drake.scenes.slider.scenario import load_scenario


@pytest.fixture(scope="module")
def built():
    return build_slider_diagram(load_scenario().with_values({"duration_s": 0.2}), "MSEA")


def interface(system):
    context = system.CreateDefaultContext()
    inputs = [
        (p.get_name(), p.size())
        for p in map(system.get_input_port, range(system.num_input_ports()))
    ]
    outputs = [
        (p.get_name(), p.size())
        for p in map(system.get_output_port, range(system.num_output_ports()))
    ]
    groups = [
        context.get_discrete_state(i).size() for i in range(context.num_discrete_state_groups())
    ]
    feedthrough = {
        (i, j)
        for i in range(system.num_input_ports())
        for j in range(system.num_output_ports())
        if system.HasDirectFeedthrough(i, j)
    }
    update = system.GetUniquePeriodicDiscreteUpdateAttribute()
    return inputs, outputs, groups, feedthrough, (update.period_sec(), update.offset_sec())


@pytest.mark.parametrize("name", ["estimator", "fsm", "controller"])
def test_the_floor_has_the_systems_ports_state_rate_and_feedthrough(built, name):
    template = getattr(built, name)
    floor = FloorSystem(template)
    assert interface(floor) == interface(template)
    # Its initial state is the template's.
    for group in range(template.CreateDefaultContext().num_discrete_state_groups()):
        np.testing.assert_array_equal(
            floor.CreateDefaultContext().get_discrete_state(group).value(),
            template.CreateDefaultContext().get_discrete_state(group).value(),
        )


def test_the_floor_diagram_runs_with_the_same_plant_and_sensor():
    scenario = load_scenario().with_values({"duration_s": 0.2})
    floor = build_slider_diagram(scenario, "MSEA", wrap_system=FloorSystem)
    assert all(isinstance(s, FloorSystem) for s in (floor.estimator, floor.fsm, floor.controller))
    simulator = Simulator(floor.diagram)
    floor.scene.set_initial_state(simulator.get_mutable_context())
    simulator.AdvanceTo(scenario.duration_s)
    # The real range sensor is in it: its samples are logged, finite.
    log = floor.loggers["range"].FindLog(simulator.get_context())
    assert log.num_samples() > 0 and np.isfinite(log.data()).all()


def test_the_arm_floor_mirrors_the_task_controller_too():
    from msea_drake.scenes.arm.diagram import build_arm_diagram
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    scenario = load_arm_scenario()
    real = build_arm_diagram(scenario, "MSEA")
    floor = build_arm_diagram(scenario, "MSEA", wrap_system=FloorSystem)
    assert isinstance(floor.scene.task, FloorSystem)
    assert interface(floor.scene.task) == interface(real.scene.task)
    assert interface(floor.stack.fsm) == interface(real.stack.fsm)
