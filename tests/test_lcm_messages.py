"""The station's contract as LCM messages, their checks, the brake and the contract data.

No network: messages are encoded and decoded in process. The decoders are
the trust boundary of the two processes (docs/hardware.md): everything a
wire can carry that is not a valid message must come back as a refusal
with its reason, never as an exception or as numbers handed to Drake.
"""

import numpy as np
import pytest
from drake import lcmt_drake_signal, lcmt_panda_command, lcmt_panda_status
from hypothesis import given
from hypothesis import strategies as st
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, PassThrough

from msea_drake.hardware.brake import BRAKE_HOLD_SPEED_RAD_PER_S, Brake
from msea_drake.hardware.messages import (
    COMMAND_CHANNEL,
    STATUS_CHANNEL,
    PerceptionCodec,
    add_command_publisher,
    add_status_publisher,
    decode_command,
    decode_status,
)
from msea_drake.scenes.arm.contract import station_contract
from msea_drake.scenes.arm.control_plant import make_arm_control_plant
from msea_drake.scenes.arm.scenario import load_arm_scenario, packaged_arm_scenarios
from msea_drake.scenes.arm.station import add_arm_station
from msea_drake.systems.range_sensor import CLOSEST_PAIR_SIZE

_LIMITS = np.full(7, 50.0)


def _published(channel: str, add_publisher, value) -> bytes:
    """The bytes Drake's sender and LCM publisher put on ``channel`` for ``value``."""
    lcm = DrakeLcm("memq://")
    received = []
    lcm.Subscribe(channel, received.append)
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource(value))
    publisher = add_publisher(builder, lcm, source.get_output_port())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    context.SetTime(0.0085)
    publisher.ForcedPublish(publisher.GetMyContextFromRoot(context))
    lcm.HandleSubscriptions(0)
    assert len(received) == 1
    return received[0]


def _status_bytes(state) -> bytes:
    return _published(
        STATUS_CHANNEL,
        lambda builder, lcm, port: add_status_publisher(builder, lcm, 7, port, _zero(builder)),
        state,
    )


def _zero(builder):
    return builder.AddSystem(ConstantVectorSource(np.zeros(7))).get_output_port()


def test_a_status_from_drakes_sender_decodes_to_its_state():
    state = np.linspace(-1.0, 1.0, 14)
    utime, decoded, reason = decode_status(_status_bytes(state), 7, None)
    assert reason is None
    assert utime == 8500  # the Context's time, in microseconds
    np.testing.assert_array_equal(decoded, state)


def test_a_command_from_drakes_sender_decodes_to_its_torque():
    torque = np.linspace(-3.0, 3.0, 7)
    data = _published(
        COMMAND_CHANNEL,
        lambda builder, lcm, port: add_command_publisher(builder, lcm, 7, port),
        torque,
    )
    utime, decoded, reason = decode_command(data, 7, _LIMITS)
    assert reason is None and utime == 8500
    np.testing.assert_array_equal(decoded, torque)


def _six_joints() -> dict:
    """The other per-joint arrays of a 6-joint status (LCM sizes them by num_joints)."""
    names = (
        "joint_position",
        "joint_position_desired",
        "joint_velocity",
        "joint_velocity_desired",
        "joint_acceleration_desired",
        "joint_torque",
        "joint_torque_desired",
        "joint_torque_external",
    )
    return {name: [0.0] * 6 for name in names}


def _status(**changes) -> bytes:
    message = lcmt_panda_status.decode(_status_bytes(np.zeros(14)))
    for name, value in changes.items():
        setattr(message, name, value)
    return message.encode()


@pytest.mark.parametrize(
    ("data", "last", "reason"),
    [
        (b"\x00garbage", None, "status garbage"),
        (_status(num_joints=6, **_six_joints()), None, "status num_joints"),
        (_status(joint_position=[float("nan")] + [0.0] * 6), None, "status not finite"),
        (_status(joint_velocity=[float("inf")] + [0.0] * 6), None, "status not finite"),
        (_status(utime=100), 200, "status old utime"),
        (_status(utime=200), 200, "status repeated"),
    ],
)
def test_a_bad_status_is_refused_with_its_reason(data, last, reason):
    assert decode_status(data, 7, last) == (None, None, reason)


def _command(**changes) -> bytes:
    message = lcmt_panda_command()
    message.utime = 5
    message.num_joint_torque = 7
    message.joint_torque = [1.0] * 7
    message.control_mode_expected = 4  # kTorque
    for name, value in changes.items():
        setattr(message, name, value)
    return message.encode()


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (b"\x01\x02", "command garbage"),
        (_command(control_mode_expected=1), "command mode"),
        (_command(num_joint_torque=6, joint_torque=[0.0] * 6), "command size"),
        (_command(num_joint_position=7, joint_position=[0.0] * 7), "command size"),
        (_command(joint_torque=[float("nan")] * 7), "command not finite"),
        (_command(joint_torque=[50.1] + [0.0] * 6), "command beyond the effort limits"),
    ],
)
def test_a_bad_command_is_refused_with_its_reason(data, reason):
    assert decode_command(data, 7, _LIMITS) == (None, None, reason)


@given(st.binary(max_size=400))
def test_any_bytes_give_a_refusal_or_finite_numbers(data):
    """Whatever arrives, a decoder returns; what it accepts is finite and sized."""
    _, state, reason = decode_status(data, 7, None)
    assert (state is None) != (reason is None)
    if state is not None:
        assert state.shape == (14,) and np.isfinite(state).all()
    _, torque, reason = decode_command(data, 7, _LIMITS)
    assert (torque is None) != (reason is None)
    if torque is not None:
        assert torque.shape == (7,) and np.all(np.abs(torque) <= _LIMITS)
    ports, reason = PerceptionCodec(("a", "b"), bubble_shape=False).decode(data)
    assert (ports is None) != (reason is None)


def test_perception_round_trips_and_refuses_another_layout():
    codec = PerceptionCodec(("human_hand", "human_forearm"), bubble_shape=True)
    pairs = np.arange(2 * CLOSEST_PAIR_SIZE, dtype=float)
    data = codec.encode(7, [0.1, np.nan], [1.0, 0.0], pairs, [0.5, 0.2, 1.0, 0.4], [0.0, 1.0, 2.0])
    ports, reason = codec.decode(data.encode())
    assert reason is None
    assert ports["timestamp"] == 7
    np.testing.assert_array_equal(ports["closest_pairs"], pairs)
    np.testing.assert_array_equal(ports["range_m"], [0.1, np.nan])  # a missing reading stays
    np.testing.assert_array_equal(ports["bubble_shape"], [0.5, 0.2, 1.0, 0.4])
    np.testing.assert_array_equal(ports["interaction_force_N"], [0.0, 1.0, 2.0])
    other = PerceptionCodec(("human_forearm", "human_hand"), bubble_shape=True)
    assert other.decode(data.encode()) == (None, "perception layout")
    nan_force = codec.encode(7, [0.1, 0.1], [1.0, 1.0], pairs, [0.0] * 4, [np.nan, 0.0, 0.0])
    assert codec.decode(nan_force.encode()) == (None, "perception force not finite")
    short = lcmt_drake_signal.decode(data.encode())
    short.dim, short.val, short.coord = 1, [0.0], ["x"]
    assert codec.decode(short.encode()) == (None, "perception size")


@pytest.mark.parametrize("name", packaged_arm_scenarios())
def test_the_contract_from_the_scenario_is_the_stations(name):
    """A remote controller derives what the in-process station hands over."""
    scenario = load_arm_scenario(name)
    builder = DiagramBuilder()
    station = add_arm_station(builder, scenario)
    contract = station_contract(scenario)
    assert contract.obstacle_names == tuple(obstacle.name for obstacle in station.arm.obstacles)
    assert contract.body_regions == station.ports.body_regions
    assert contract.bubble_shape == (station.ports.bubble_shape is not None)
    theirs = station.ports.robot_geometries
    assert [body for body, _ in contract.robot_geometries] == [body for body, _ in theirs]
    for (_, mine), (_, pose) in zip(contract.robot_geometries, theirs, strict=True):
        assert mine.IsExactlyEqualTo(pose)


def test_the_brake_stops_a_moving_arm_and_holds_it_within_the_limits():
    scenario = load_arm_scenario("arm")
    control = make_arm_control_plant(scenario.robot)
    brake = Brake(control)
    builder = DiagramBuilder()
    station = add_arm_station(builder, scenario)
    torque = builder.AddSystem(PassThrough(7))
    builder.ExportInput(torque.get_input_port(), "torque")
    builder.Connect(torque.get_output_port(), station.ports.joint_torque)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    station.set_initial_state(context)
    plant = station.arm.plant
    plant_context = plant.GetMyContextFromRoot(context)
    plant.SetVelocities(plant_context, station.arm.robot_model, np.full(7, 0.5))
    limits = np.asarray(control.torque_limits_N_m)
    speeds, positions = [], []
    for step in range(600):
        state = station.ports.robot_state.Eval(plant_context).copy()
        command = brake.torque(state)
        assert np.all(np.abs(command) <= limits)
        diagram.get_input_port(0).FixValue(context, command)
        simulator.AdvanceTo((step + 1) * 1e-3)
        speeds.append(np.max(np.abs(state[7:])))
        positions.append(state[:7])
    # Damped with tau = 0.05 s: at rest within 0.3 s (6 time constants), then held.
    assert speeds[0] == pytest.approx(0.5)
    assert max(speeds[300:]) < BRAKE_HOLD_SPEED_RAD_PER_S
    drift = np.max(np.abs(np.asarray(positions[599]) - np.asarray(positions[300])))
    assert drift < 1e-3


@pytest.mark.parametrize("command", ["robot-sim", "control"])
def test_a_bad_scenario_is_one_line_and_exit_2(command, tmp_path, capsys):
    from msea_drake.cli import EXIT_BAD_INPUT, main

    code = main([command, "--scenario", str(tmp_path / "nope.yaml"), "--out", str(tmp_path)])
    assert code == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nope.yaml" in err
    assert not (tmp_path / "summary.json").exists() and not (tmp_path / "loop.json").exists()
