"""The arm's world as a station with ports (msea_drake.scenes.arm.station).

The controller side may read the station only through its port contract
(``StationPorts``) and write only its joint torque: that is the seam a
controller in another process, or on a real robot, plugs into. The station
alone, held by gravity compensation, is a working world: the robot stays at
home, the sensor reads the true gaps within its noise, and no force is felt
before a contact.
"""

import numpy as np
import pytest
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from msea_drake.scenes.arm.diagram import build_arm_diagram
from msea_drake.scenes.arm.scenario import ARM_CONTROLLER_NAMES, load_arm_scenario
from msea_drake.scenes.arm.station import StationPorts, add_arm_station
from msea_drake.scenes.arm.world import make_arm_control_plant
from msea_drake.systems.range_sensor import CLOSEST_PAIR_FIELDS, CLOSEST_PAIR_SIZE

_GAP = CLOSEST_PAIR_FIELDS.index("gap_m")


def _station_system_names(scenario) -> set:
    """The names of the systems a station adds (built alone)."""
    builder = DiagramBuilder()
    add_arm_station(builder, scenario)
    return {system.get_name() for system in builder.GetSystems()}


def _contract(ports: StationPorts) -> tuple[set, tuple]:
    """(the contract's output ports, its input port) as (system name, port name)."""
    outputs = {
        (port.get_system().get_name(), port.get_name())
        for port in (
            ports.robot_state,
            ports.range_m,
            ports.range_valid,
            ports.closest_pairs,
            ports.bubble_shape,
            ports.interaction_force_N,
        )
        if port is not None
    }
    torque = ports.joint_torque
    return outputs, (torque.get_system().get_name(), torque.get_name())


def _is_logging(system) -> bool:
    """Loggers and the logging holds read the simulator's outputs, not the controller."""
    name = system.get_name()
    return (
        type(system).__name__ == "VectorLogSink"
        or name.startswith("log_")
        or name == "human_contact_force_hold"
    )


@pytest.mark.parametrize(
    ("scenario_name", "controller_name"),
    [("arm", name) for name in ARM_CONTROLLER_NAMES] + [("arm_depth_camera", "MSEA")],
)
def test_the_controller_side_uses_only_the_station_ports(scenario_name, controller_name):
    scenario = load_arm_scenario(scenario_name)
    station_names = _station_system_names(scenario)
    built = build_arm_diagram(scenario, controller_name)
    outputs, torque = _contract(built.scene.ports)
    if scenario_name == "arm_depth_camera":
        assert built.scene.ports.bubble_shape is not None
    read, written = set(), set()
    for (destination, input_index), (
        source,
        output_index,
    ) in built.diagram.connection_map().items():
        source_in = source.get_name() in station_names
        destination_in = destination.get_name() in station_names
        output = (source.get_name(), source.get_output_port(output_index).get_name())
        port_in = (destination.get_name(), destination.get_input_port(input_index).get_name())
        if source_in and not destination_in and not _is_logging(destination):
            assert output in outputs, f"{output} -> {port_in} bypasses the station's ports"
            read.add(output)
        if destination_in and not source_in:
            assert port_in == torque, f"{output} -> {port_in} writes into the station"
            written.add(port_in)
    # The whole contract is used: state, readings, pairs, F_I; torque back.
    assert written == {torque}
    assert read == outputs


def test_the_station_alone_holds_the_robot_and_senses_the_person():
    scenario = load_arm_scenario("arm")
    builder = DiagramBuilder()
    station = add_arm_station(builder, scenario)
    ports = station.ports
    control = make_arm_control_plant(scenario.robot)
    joints = control.info.num_joints
    gravity = builder.AddNamedSystem(
        "gravity_compensation",
        InverseDynamics(control.plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation),
    )
    builder.Connect(ports.robot_state, gravity.get_input_port_estimated_state())
    builder.Connect(gravity.get_output_port_generalized_force(), ports.joint_torque)
    period_s = scenario.robot.control_period_s
    logs = {
        name: LogVectorOutput(port, builder, period_s)
        for name, port in (
            ("state", ports.robot_state),
            ("range", ports.range_m),
            ("valid", ports.range_valid),
            ("pairs", ports.closest_pairs),
            ("force", ports.interaction_force_N),
        )
    }
    diagram = builder.Build()
    count = ports.num_obstacles
    assert ports.joint_torque.size() == joints
    assert ports.robot_state.size() == 2 * joints
    assert ports.range_m.size() == ports.range_valid.size() == count
    assert ports.closest_pairs.size() == CLOSEST_PAIR_SIZE * count
    assert ports.interaction_force_N.size() == 3
    assert len(ports.robot_geometries) == len(station.arm.robot_geometry_ids)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(3))
    station.set_initial_state(context)
    arm = station.arm
    home = arm.plant.GetDefaultPositions(arm.robot_model)
    simulator.AdvanceTo(0.3)
    context = simulator.get_context()
    data = {name: log.FindLog(context).data() for name, log in logs.items()}
    # Gravity compensation on the same model holds the arm at home
    # (Drake's exact inverse dynamics; only the integration error remains).
    q = data["state"][:joints]
    assert np.max(np.abs(q - home[:, np.newaxis])) < 1e-3
    gaps = data["pairs"].reshape(count, CLOSEST_PAIR_SIZE, -1)[:, _GAP, :]
    # Before the person reaches the arm nothing touches, so F_I = 0.
    assert np.all(gaps > 0.0)
    np.testing.assert_allclose(data["force"], 0.0, atol=1e-9)
    # A valid reading is the true gap plus N(0, sigma^2) noise, held for T_s:
    # within 6 sigma of a gap from the last T_s (the gaps move < 1 mm in it).
    sigma_m = scenario.sensor.noise_sigma_m
    valid = data["valid"] > 0.5
    assert valid.mean() > 0.5
    error = np.abs(data["range"] - gaps)[valid]
    assert np.max(error) < 6.0 * sigma_m + 2e-3


def test_the_remote_controller_side_does_not_import_the_worlds_builder():
    """The controller process builds no plant of the world (docs/hardware.md)."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "import msea_drake.hardware.control, msea_drake.scenes.arm.controller_diagram\n"
        "print(sorted(m for m in sys.modules if m.startswith('msea_drake.')))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    loaded = result.stdout
    assert "msea_drake.scenes.arm.controller_diagram" in loaded
    for builder in ("msea_drake.scenes.arm.world'", "msea_drake.scenes.arm.station'"):
        assert builder not in loaded, f"{builder} imported by the controller side"
    assert "msea_drake.humans.scene'" not in loaded
