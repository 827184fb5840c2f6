"""The speed benchmarks' per-system split counts every Python callback once a tick.

``benchmarks/callback_split.py`` is what tells a cache miss (a callback run
twice in a tick) from real work; this checks its counts on a short paper run
and, through them, that the MSEA stack runs each of its callbacks exactly once
per control tick.
"""

import pathlib
import sys

import pytest
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator

from msea_drake.scenes.slider.diagram import build_slider_diagram
from msea_drake.scenes.slider.scenario import load_scenario

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "benchmarks"))
from callback_split import instrumented, split_per_tick, timed_advance

_DURATION_S = 0.2


@pytest.fixture(scope="module")
def split():
    scenario = load_scenario().with_values({"duration_s": _DURATION_S})
    with instrumented() as split:
        built = build_slider_diagram(scenario, "MSEA")
        simulator = Simulator(built.diagram)
        context = simulator.get_mutable_context()
        built.diagram.SetRandomContext(context, RandomGenerator(0))
        built.scene.set_initial_state(context)
        simulator.Initialize()
        split.reset()
        cpu_s = timed_advance(simulator, _DURATION_S)
    ticks = round(_DURATION_S / scenario.robot.control_period_s)
    return split_per_tick(split, ticks, cpu_s), ticks


def test_every_stack_callback_runs_once_a_tick(split):
    table, ticks = split
    systems = table["systems"]
    expected = {
        "stage_fsm": ("event:_update",),
        "msea_controller": ("cache:_calc_tick", "output:force_N", "event:_update"),
    }
    for name, callbacks in expected.items():
        for label in callbacks:
            calls = systems[name]["callbacks"][label]["calls_per_tick"] * ticks
            # The loggers' final publish at the end time may add one.
            assert round(calls) in (ticks, ticks + 1), (name, label, calls)
    assert table["more_than_once_per_tick"] == []


def test_the_laws_are_booked_under_their_system(split):
    table, _ = split
    fsm = table["systems"]["stage_fsm"]
    controller = table["systems"]["msea_controller"]
    assert "core:safety_metric" in fsm["callbacks"]
    assert "core:step_fsm" in fsm["callbacks"]
    assert "core:MseaController.step" in controller["callbacks"]
    for entry in (fsm, controller):
        parts = ("glue", "inputs", "core", "drake")
        total = sum(entry[f"{part}_us_per_tick"] for part in parts)
        assert total == pytest.approx(entry["us_per_tick"], abs=0.05)
        assert entry["core_us_per_tick"] > 0.0
    # The parts add up to the thread's CPU time of the run; the wrappers'
    # own cost is taken out of the frames that paid it.
    parts = ("python", "rest", "instrumentation")
    assert sum(table[f"{part}_us_per_tick"] for part in parts) == pytest.approx(
        table["total_us_per_tick"], abs=0.05
    )
    assert 0.0 < table["python_us_per_tick"] < table["total_us_per_tick"]
    assert 0.0 < table["wrapper_overhead_us_per_call"] < 50.0


def test_the_patches_are_undone_after_the_block():
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.systems.framework import InputPort, LeafSystem

    import msea_drake.systems.stage_fsm as stage_fsm

    patched = (
        (LeafSystem, "DeclareVectorOutputPort"),
        (InputPort, "Eval"),
        (MultibodyPlant, "CalcMassMatrix"),
        (stage_fsm, "safety_metric"),
    )
    before = [vars(owner)[name] for owner, name in patched]
    with instrumented():
        inside = [vars(owner)[name] for owner, name in patched]
    after = [vars(owner)[name] for owner, name in patched]
    assert all(a is not b for a, b in zip(inside, before, strict=True))
    assert all(a is b for a, b in zip(after, before, strict=True))
