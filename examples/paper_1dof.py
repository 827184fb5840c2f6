"""The paper's Section V, built step by step: the template for your own robot.

Builds the MSEA diagram from msea_drake's public pieces (the slider scene with
Drake contact, the MSEA stack: range sensor, PerceptionEstimator, StageFsm,
TankImpedanceController; Meshcat), simulates it and prints the metrics. Every
number comes from the scenario (``msea_drake/scenarios/paper.yaml`` or
``--scenario``). ``msea_drake.scenes.slider.diagram`` does the same wiring for all
three controllers, with more loggers.

Run:
    python examples/paper_1dof.py                      # 4 pi s, prints metrics
    python examples/paper_1dof.py --meshcat            # also shows it in a browser
    python examples/paper_1dof.py --duration 2.0 --controller IC
"""

import argparse
import time

from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from msea_drake.controllers.registry import MSEA
from msea_drake.diagrams.meshcat_server import HOST_HELP, LOCALHOST, start_meshcat
from msea_drake.diagrams.msea_stack import add_msea_stack
from msea_drake.scenes.slider.diagram import scene_config
from msea_drake.scenes.slider.scenario import CONTROLLER_NAMES, load_scenario
from msea_drake.scenes.slider.world import add_slider_scene
from msea_drake.systems.controller import TELEMETRY_FIELDS


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=None, help="scenario YAML (default: the paper's)")
    parser.add_argument("--controller", default=MSEA, choices=CONTROLLER_NAMES)
    parser.add_argument("--duration", type=float, default=None, help="simulated time (s)")
    parser.add_argument("--seed", type=int, default=None, help="sensor-noise seed")
    parser.add_argument(
        "--meshcat",
        action="store_true",
        help="show the run in Meshcat in real time; keep the page open until Ctrl-C",
    )
    parser.add_argument("--host", default=LOCALHOST, help=f"with --meshcat: {HOST_HELP}")
    args = parser.parse_args()

    # 1. Parameters: a validated scenario (the Section V values by default).
    scenario = load_scenario(args.scenario)
    duration_s = scenario.duration_s if args.duration is None else args.duration
    seed = scenario.seed if args.seed is None else args.seed
    period_s = scenario.robot.control_period_s

    builder = DiagramBuilder()
    # 2. The physical scene: the 1-DOF robot, the moving obstacle, compliant
    #    contact with k_m from the scenario (eqs. 2-3), the reference x_V(t).
    scene = add_slider_scene(builder, scene_config(scenario))
    # 3. The stack: noisy range sensor -> eq. (11) estimator -> eq. (7)
    #    metric and the three-stage FSM (Remark 8) -> the controller with its
    #    energy tank (eqs. 12-24), acting along each obstacle's contact axis.
    stack = add_msea_stack(builder, scene, scenario.stack_config(), args.controller)

    force_log = LogVectorOutput(scene.interaction_force_output_port, builder, period_s)
    telemetry_log = LogVectorOutput(stack.controller.GetOutputPort("telemetry"), builder, period_s)

    # 4. Optional: Meshcat with the safety bubbles coloured by stage.
    meshcat = visualizer = None
    if args.meshcat:
        from msea_drake.diagrams.visualization import add_visualization

        meshcat = start_meshcat(args.host)  # localhost unless --host says otherwise
        visualizer = add_visualization(
            builder, scene, stack.fsm, stack.controller, scenario, meshcat
        )
        print(f"Meshcat: {meshcat.web_url()} (open it now; the run starts in 3 s)")
        time.sleep(3.0)

    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(seed))
    scene.set_initial_state(context)
    if visualizer is not None:
        simulator.set_target_realtime_rate(1.0)
        visualizer.StartRecording()
    simulator.AdvanceTo(duration_s)

    forces = force_log.FindLog(context).data()[0]
    # The telemetry is latched: sample i holds tick i - 1 (sample 0: none).
    telemetry = telemetry_log.FindLog(context).data()[:, 1:]
    stage = telemetry[TELEMETRY_FIELDS.index("applied_stage")]
    tank = telemetry[TELEMETRY_FIELDS.index("tank_energy_J")]
    print(f"{args.controller} on scenario '{scenario.name}', seed {seed}")
    print(f"  simulated time   {duration_s:8.3f} s")
    print(f"  peak |F_I|       {abs(forces).max():8.2f} N")
    print(f"  stage switches   {int((stage[1:] != stage[:-1]).sum()):8d}")
    print(f"  min tank energy  {tank.min():8.3f} J")

    if visualizer is not None:
        visualizer.StopRecording()
        visualizer.PublishRecording()
        print(f"Replay with the animation controls at {meshcat.web_url()}; Ctrl-C to quit.")
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass


if __name__ == "__main__":
    main()
