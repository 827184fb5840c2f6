"""Fuzzing the arm's LeafSystems through FixValue inputs (the Reliability issue).

The standard of ``tests/test_fuzz_systems.py`` carried to the arm: every
system of the arm diagram that takes robot-side signals gets random,
realistic, extreme (1e308, denormals, far outside the joint range) and
non-finite (NaN, +-inf) inputs, tick after tick from a seeded generator, so
a failure is reproducible from the printed tick. It must neither raise nor
end the process (Drake's failed input assertions arrive in Python as
``SystemExit``, so every tick catches ``BaseException``), and:

- ``ArmTaskController``: every output finite, the torque within the limits,
  the fault flag 0 or 1 and latched once raised (3000 ticks, about 4 s:
  each evaluates the arm model and all six outputs; numpy's overflow
  warnings on the extreme inputs are expected);
- ``RangeSensor``: ``closest_pairs`` finite for any finite robot and hand
  pose (a normal of an exact touch, |gap| < 1e-9 m, may be NaN: documented,
  the controller keeps its last axis), the range outputs finite or the
  dropout NaN with validity 0 (2000 poses: each is a SceneGraph query);
- ``ArmBubbleVisualizer``: publishing hostile telemetry, witness points,
  decisions and stages never raises (10^4 publishes).

The same bounds on the ArmTaskController as a Hypothesis property (issue 25:
every input port hostile, finite garbage to 1e300 included; the budgets of
``tests/hypothesis_profiles.py``), and a short closed-loop run whose
summary counts no input fault.
"""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis_profiles import safe_side

from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm
from msea_drake.scenes.arm.scenario import load_arm_scenario
from msea_drake.systems.arm_bubble_visualizer import ArmBubbleVisualizer
from msea_drake.systems.arm_task_controller import TASK_TELEMETRY_FIELDS
from msea_drake.systems.controller import TELEMETRY_FIELDS
from msea_drake.systems.range_sensor import CLOSEST_PAIR_FIELDS, CLOSEST_PAIR_SIZE
from msea_drake.systems.stage_fsm import DECISION_FIELDS

EDGES = np.array([1e308, -1e308, 5e-324, -5e-324, 1e-310, 0.0, math.nan, math.inf, -math.inf])
NON_FINITE = np.array([math.nan, math.inf, -math.inf])
_GAP = CLOSEST_PAIR_FIELDS.index("gap_m")
_NORMAL = CLOSEST_PAIR_FIELDS.index("normal_x")
_GEOMETRY_INDEX = CLOSEST_PAIR_FIELDS.index("robot_geometry_index")


@pytest.fixture(scope="module")
def built():
    built = build_arm_diagram(load_arm_scenario(), "MSEA")
    context = built.diagram.CreateDefaultContext()
    built.scene.set_initial_state(context)
    return built, context


def _hostile(rng, nominal: np.ndarray, scale: float) -> np.ndarray:
    """``nominal`` with noise of ``scale`` and, in about 3 of 10 draws, edge values.

    An edge draw replaces each entry with probability 0.3 by an entry of
    ``EDGES`` or a finite value of random magnitude up to 1e300.
    """
    values = nominal + scale * rng.normal(size=nominal.shape)
    kind = rng.integers(10)
    if kind < 3:
        mask = rng.random(nominal.shape) < 0.3
        values[mask] = EDGES[rng.integers(EDGES.size, size=int(mask.sum()))]
    elif kind == 3:
        mask = rng.random(nominal.shape) < 0.3
        values[mask] = rng.choice([-1.0, 1.0], int(mask.sum())) * 10.0 ** rng.uniform(
            -300, 300, int(mask.sum())
        )
    return values


def _call(what: str, tick: int, function):
    try:
        return function()
    except BaseException as error:  # SystemExit from a Drake assertion too
        pytest.fail(f"{what} raised {type(error).__name__} at tick {tick}: {error}")


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_arm_task_controller_with_hostile_inputs(built):
    built, root_context = built
    task = built.scene.task
    count = task.num_obstacles
    context = task.CreateDefaultContext()
    # Nominal inputs: the diagram's at the initial state.
    task_context = task.GetMyContextFromRoot(root_context)
    nominal = {
        task.get_input_port(i).get_name(): task.get_input_port(i).Eval(task_context).copy()
        for i in range(task.num_input_ports())
    }
    limits = np.asarray(built.scene.control.torque_limits_N_m)
    outputs = [task.get_output_port(i) for i in range(task.num_output_ports())]
    fault_port = task.GetOutputPort("fault")
    rng = np.random.default_rng(2024)
    latched = False
    faults = 0
    for tick in range(3000):
        context.SetTime(1e-3 * tick)
        state = _hostile(rng, nominal["robot_state"], 0.3)
        reference = _hostile(rng, nominal["reference"], 0.2)
        pairs = _hostile(rng, nominal["closest_pairs"], 0.05).reshape(count, CLOSEST_PAIR_SIZE)
        if rng.random() < 0.2:  # exact touches: tiny gaps, NaN normals
            pairs[:, _GAP] = rng.choice([0.0, 1e-7, -1e-7], count)
            pairs[:, _NORMAL : _NORMAL + 3] = rng.choice(NON_FINITE, (count, 3))
        if rng.random() < 0.1:  # geometry indices out of range
            pairs[:, _GEOMETRY_INDEX] = rng.choice([-1.0, 1e9, math.nan, 2.5], count)
        decision = _hostile(rng, nominal["decision"], 1.0)
        values = {
            "robot_state": state,
            "reference": reference,
            "closest_pairs": pairs.ravel(),
            "axis_state": _hostile(rng, nominal["axis_state"], 0.1),
            "decision": decision,
            "axis_force_N": _hostile(rng, np.zeros(1), 50.0),
            "applied_axis_force_N": _hostile(rng, np.zeros(1), 50.0),
        }
        for name, value in values.items():
            task.GetInputPort(name).FixValue(context, value)
        for port in outputs:
            value = _call(port.get_name(), tick, lambda port=port: port.Eval(context))
            assert np.isfinite(value).all(), (tick, port.get_name(), values)
        torque = task.GetOutputPort("actuation").Eval(context)
        assert (np.abs(torque) <= limits).all(), (tick, torque)
        fault = fault_port.Eval(context)[0]
        assert fault in (0.0, 1.0)
        assert fault == 1.0 or not latched, f"the fault flag dropped at tick {tick}"
        faults += fault == 1.0 and not latched
        latched = fault == 1.0
        _call(
            "the fault latch",
            tick,
            lambda: context.SetDiscreteState(task.EvalUniquePeriodicDiscreteUpdate(context)),
        )
        if rng.random() < 0.01:  # a fresh run now and then: the latch starts at 0
            context.get_mutable_discrete_state_vector().SetAtIndex(0, 0.0)
            latched = False
    assert faults > 0  # the generator does reach the safe action


def test_range_sensor_closest_pairs_for_any_finite_pose(built):
    built, root_context = built
    plant = built.scene.plant
    context = root_context.Clone()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    sensor = built.stack.sensor
    sensor_context = sensor.GetMyMutableContextFromRoot(context)
    count = sensor.num_obstacles
    home = plant.GetPositions(plant_context).copy()
    rng = np.random.default_rng(7)
    noise_port = sensor.get_noise_input_port()
    dropout_port = sensor.get_dropout_input_port()
    for tick in range(2000):
        # Finite poses only: Drake itself refuses a non-finite state (the
        # ArmTaskController checks it before handing it on).
        q = home + rng.normal(size=home.size) * rng.choice([0.05, 0.5, 3.0, 1e3])
        plant.SetPositions(plant_context, q)
        noise_port.FixValue(sensor_context, _hostile(rng, np.zeros(count), 1.0))
        dropout_port.FixValue(sensor_context, _hostile(rng, np.full(count, 0.5), 0.3))
        pairs = _call(
            "closest_pairs",
            tick,
            lambda: sensor.GetOutputPort("closest_pairs").Eval(sensor_context),
        ).reshape(count, CLOSEST_PAIR_SIZE)
        touching = np.abs(pairs[:, _GAP]) < 1e-9
        finite = np.isfinite(pairs)
        finite[:, _NORMAL : _NORMAL + 3] |= touching[:, np.newaxis]
        assert finite.all(), (tick, q, pairs)
        ranges = sensor.get_range_output_port().Eval(sensor_context)
        valid = sensor.get_valid_output_port().Eval(sensor_context)
        assert set(valid.tolist()) <= {0.0, 1.0}
        assert np.isfinite(ranges[valid == 1.0]).all(), (tick, ranges, valid)


def test_arm_bubble_visualizer_with_hostile_inputs():
    from pydrake.geometry import Meshcat, MeshcatParams

    count = 2
    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    system = ArmBubbleVisualizer(meshcat, count)
    context = system.CreateDefaultContext()
    rng = np.random.default_rng(3)
    sizes = {
        "task_telemetry": len(TASK_TELEMETRY_FIELDS),
        "obstacle_witness_W": 3 * count,
        "decision": len(DECISION_FIELDS),
        "telemetry": len(TELEMETRY_FIELDS),
    }
    for tick in range(10_000):
        context.SetTime(1e-3 * tick)
        for name, size in sizes.items():
            system.GetInputPort(name).FixValue(context, _hostile(rng, np.zeros(size), 1.0))
        _call("publish", tick, lambda: system.ForcedPublish(context))


# Port values of the property test: the nominal one, or hostile entries.
_hostile_float = st.one_of(
    st.floats(),
    st.sampled_from([1e300, -1e300, 1e308, 5e-324, math.nan, math.inf, -math.inf]),
)
_CHECKED_PORTS = ("robot_state", "reference", "axis_state", "axis_force_N", "applied_axis_force_N")


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@safe_side(40)
@given(data=st.data())
def test_arm_task_controller_bounds_hold_for_any_input(built, data):
    """|tau| within the torque limits, finite outputs, and the fault flag
    raised on every tick with a non-finite robot state, reference, axis
    state or axis force (its safe action: gravity compensation or zero)."""
    built, root_context = built
    task = built.scene.task
    task_context = task.GetMyContextFromRoot(root_context)
    context = task.CreateDefaultContext()
    limits = np.asarray(built.scene.control.torque_limits_N_m)
    for tick in range(data.draw(st.integers(1, 3), label="ticks")):
        context.SetTime(1e-3 * tick)
        values = {}
        for i in range(task.num_input_ports()):
            port = task.get_input_port(i)
            value = port.Eval(task_context).copy()
            mask = data.draw(st.lists(st.booleans(), min_size=value.size, max_size=value.size))
            for j, hostile in enumerate(mask):
                if hostile:
                    value[j] = data.draw(_hostile_float)
            values[port.get_name()] = value
            port.FixValue(context, value)
        for index in range(task.num_output_ports()):
            port = task.get_output_port(index)
            value = _call(port.get_name(), tick, lambda port=port: port.Eval(context))
            assert np.isfinite(value).all(), (tick, port.get_name(), values)
        torque = task.GetOutputPort("actuation").Eval(context)
        assert (np.abs(torque) <= limits).all(), (tick, torque, values)
        fault = task.GetOutputPort("fault").Eval(context)[0]
        if not all(np.isfinite(values[name]).all() for name in _CHECKED_PORTS):
            assert fault == 1.0, (tick, values)
        _call(
            "the fault latch",
            tick,
            lambda: context.SetDiscreteState(task.EvalUniquePeriodicDiscreteUpdate(context)),
        )


def test_arm_run_counts_no_input_fault(built):
    """A short MSEA run of the shipped arm: the summary's counts are all 0."""
    built, _ = built
    log = simulate_arm(built, duration_s=0.05)
    assert log.input_faults == {"range_samples": 0, "force_ticks": 0, "controller_ticks": 0}
    assert not log.fault_latched
