"""MSEA on a 7-DOF Panda along the predicted contact direction, built step by step.

A Panda sweeps its TCP (a pick-and-place-like path) through where a human
hand reaches in. The diagram is wired from msea_drake's public pieces: the
arm scene (plant, table, human hand and forearm on a soft hold, hydroelastic
contact), the arm's projection and task-space torque (ArmMseaScene around an
ArmTaskController), and the same MSEA stack as the paper's slider (range
sensor, PerceptionEstimator, StageFsm, TankImpedanceController). Every
number comes from the scenario (``msea_drake/scenarios/arm.yaml`` or
``--scenario``). ``msea_drake.scenes.arm.diagram.build_arm_diagram`` does the same
wiring with more loggers; ``msea-drake arm`` runs all three controllers.

Run:
    python examples/arm_obstacle.py                     # 6 s, prints metrics
    python examples/arm_obstacle.py --meshcat           # also shows it in a browser
    python examples/arm_obstacle.py --controller IC --duration 3
"""

import argparse
import time

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, ZeroOrderHold

from msea_drake.controllers.registry import MSEA, controller_spec
from msea_drake.diagrams.meshcat_server import HOST_HELP, LOCALHOST, start_meshcat
from msea_drake.diagrams.msea_stack import add_msea_stack
from msea_drake.scenes.arm.diagram import ArmMseaScene
from msea_drake.scenes.arm.scenario import ARM_CONTROLLER_NAMES, load_arm_scenario
from msea_drake.scenes.arm.station import add_arm_station
from msea_drake.systems.arm_task_controller import TASK_TELEMETRY_FIELDS
from msea_drake.systems.controller import TELEMETRY_FIELDS


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=None, help="arm scenario YAML (default: arm.yaml)")
    parser.add_argument("--controller", default=MSEA, choices=ARM_CONTROLLER_NAMES)
    parser.add_argument("--duration", type=float, default=None, help="simulated time (s)")
    parser.add_argument("--seed", type=int, default=None, help="sensor-noise seed")
    parser.add_argument("--contact", default=None, choices=("hydroelastic_with_fallback", "point"))
    parser.add_argument(
        "--meshcat", action="store_true", help="show the run in Meshcat; keep it until Ctrl-C"
    )
    parser.add_argument("--host", default=LOCALHOST, help=f"with --meshcat: {HOST_HELP}")
    args = parser.parse_args()

    # 1. Parameters: a validated arm scenario.
    scenario = load_arm_scenario(args.scenario)
    duration_s = scenario.duration_s if args.duration is None else args.duration
    seed = scenario.seed if args.seed is None else args.seed
    period_s = scenario.robot.control_period_s

    builder = DiagramBuilder()
    # 2. The world as a station with ports: the Panda at q(0) (the TCP on its
    #    reference, by inverse kinematics), the table, the hand and forearm
    #    (ISO/TS 15066 masses, compliant hydroelastic capsules) driven along
    #    their path, the noisy range sensor and the force on the person. Its
    #    ports (joint torque in; state, readings, closest pairs, F_I out) are
    #    all the controller side sees (docs/hardware.md).
    station = add_arm_station(builder, scenario, contact_model=args.contact)
    arm = station.arm
    # 3. The controller side on those ports: the TCP reference, and one
    #    ArmTaskController that projects the robot on each obstacle's axis u
    #    (m_u, F_m,u, v_u at the closest point) and turns the axis force into
    #    joint torques (task impedance orthogonal to u, posture, gravity).
    #    What the controller uses from the scene is in its row of the
    #    controller table (docs/controllers.md): SEA's damping across u, and
    #    for SSM the TCP reference replayed at the S_p-allowed path rate.
    #    MSEA's neighbour guard damps the approach toward the parts that are
    #    not the critical one. The controller side reads only what
    #    ``scenario.controller_config()`` derives from the scenario.
    spec = controller_spec(args.controller)
    scene = ArmMseaScene(
        builder,
        station,
        scenario.controller_config(),
        sea="orthogonal_damping" in spec.uses,
        time_scaled="path_time_scaling" in spec.uses,
        neighbour_guard="neighbour_guard" in spec.uses,
    )
    # 4. The unchanged stack on the station's sensor: eq. (11) estimator ->
    #    eq. (7) metric per obstacle and the FSM -> the law along u. PFL's
    #    speed cap reads each obstacle's ISO/TS 15066 body region.
    stack = add_msea_stack(
        builder,
        scene,
        scenario.stack_config(body_regions=station.ports.body_regions),
        args.controller,
        sensor=station.sensor,
    )
    scene.connect_time_scaling(builder, stack)

    # 5. Loggers. The contact forces depend on the actuation: a ZeroOrderHold
    #    keeps their logger from running the controller a second time a step.
    force_hold = builder.AddSystem(ZeroOrderHold(period_s, 3 * len(arm.obstacles)))
    builder.Connect(scene.human_contact_forces_output_port, force_hold.get_input_port())
    force_log = LogVectorOutput(force_hold.get_output_port(), builder, period_s)
    task_log = LogVectorOutput(scene.task.GetOutputPort("task_telemetry"), builder, period_s)
    telemetry_log = LogVectorOutput(stack.controller.GetOutputPort("telemetry"), builder, period_s)
    stage_log = LogVectorOutput(stack.fsm.GetOutputPort("stage"), builder, period_s)

    meshcat = None
    if args.meshcat:
        from pydrake.geometry import MeshcatVisualizer
        from pydrake.multibody.meshcat import ContactVisualizer

        meshcat = start_meshcat(args.host)  # localhost unless --host says otherwise
        MeshcatVisualizer.AddToBuilder(builder, arm.scene_graph, meshcat)
        ContactVisualizer.AddToBuilder(builder, arm.plant, meshcat)
        print(f"Meshcat: {meshcat.web_url()}")

    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(seed))
    scene.set_initial_state(context)
    simulator.set_target_realtime_rate(1.0 if meshcat else 0.0)
    start = time.perf_counter()
    simulator.AdvanceTo(duration_s)
    wall_s = time.perf_counter() - start

    forces = force_log.FindLog(context).data().reshape(len(arm.obstacles), 3, -1).sum(axis=0)
    magnitude = np.linalg.norm(forces, axis=0)
    task = task_log.FindLog(context).data()
    tcp = task[[TASK_TELEMETRY_FIELDS.index(f"tcp_{a}_m") for a in "xyz"]]
    reference = task[[TASK_TELEMETRY_FIELDS.index(f"reference_{a}_m") for a in "xyz"]]
    error = np.linalg.norm(reference - tcp, axis=0)
    speed = task[TASK_TELEMETRY_FIELDS.index("approach_speed_m_per_s")]
    energy = telemetry_log.FindLog(context).data()[TELEMETRY_FIELDS.index("total_energy_J")]
    stage = stage_log.FindLog(context).data()[0]
    touches = np.flatnonzero(np.diff((magnitude > 1e-6).astype(int)) == 1) + 1
    print(f"{args.controller}: {duration_s:.2f} s simulated in {wall_s:.2f} s")
    print(f"peak |F_I| on the human: {magnitude.max():.2f} N")
    print(f"contacts: {touches.size}")
    if touches.size:
        print(f"largest approach speed along u at a touch: {speed[touches].max():.3f} m/s")
    print(f"TCP tracking RMSE: {np.sqrt(np.mean(error**2)):.4f} m")
    print(f"largest energy along u: {energy.max():.3f} J")
    print(
        f"time in Stage II / III: {np.mean(stage == 2) * duration_s:.2f} / "
        f"{np.mean(stage == 3) * duration_s:.2f} s"
    )
    if meshcat is not None:
        print("Ctrl-C to quit")
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass


if __name__ == "__main__":
    main()
