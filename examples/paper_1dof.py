"""The paper's Section V, built step by step: the template for your own robot.

Builds the MSEA diagram with msea_drake's public pieces (Drake plant and
contact, range sensor, PerceptionEstimator, StageFsm, TankImpedanceController,
Meshcat), simulates it and prints the metrics. ``msea_drake.diagrams.one_dof``
does the same wiring for all three controllers; this file spells it out.

Run:
    python examples/paper_1dof.py                 # 4 pi s, prints metrics
    python examples/paper_1dof.py --meshcat       # also shows it in a browser
    python examples/paper_1dof.py --duration 2.0
"""

import argparse

from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, Sine

from msea_drake.core.controllers import MseaController
from msea_drake.diagrams.one_dof import scene_config
from msea_drake.diagrams.one_dof_scene import add_one_dof_scene
from msea_drake.scenario import load_scenario
from msea_drake.systems.controller import TELEMETRY_FIELDS, TankImpedanceController
from msea_drake.systems.perception import PerceptionEstimator
from msea_drake.systems.range_sensor import add_range_sensor
from msea_drake.systems.stage_fsm import StageFsm


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None, help="simulated time (s)")
    parser.add_argument("--seed", type=int, default=0, help="sensor-noise seed")
    parser.add_argument("--meshcat", action="store_true", help="show the run in Meshcat")
    args = parser.parse_args()

    # 1. Parameters: the Section V scenario (validated core objects).
    scenario = load_scenario()
    duration_s = args.duration or scenario.duration_s

    builder = DiagramBuilder()
    # 2. The physical scene: 1-DOF robot, moving obstacle, point contact with
    #    k_m = 100 N/m (eqs. 2-3).
    scene = add_one_dof_scene(builder, scene_config(scenario))
    # 3. A noisy range sensor (SceneGraph signed distance, 5 mm, 50 Hz) and the
    #    3-sigma estimator of eq. (11).
    sensor = add_range_sensor(builder, scene, sigma_m=0.005, sample_period_s=0.02)
    estimator = builder.AddSystem(PerceptionEstimator(scenario.estimator))
    builder.Connect(sensor.GetOutputPort("range_m"), estimator.GetInputPort("range_m"))
    builder.Connect(sensor.GetOutputPort("valid"), estimator.GetInputPort("range_valid"))
    # 4. The safety metric of eq. (7) and the three-stage FSM (Remark 8).
    fsm = builder.AddSystem(
        StageFsm(scenario.metric, scenario.msea.switching, scenario.robot.mass_kg, 1e-3)
    )
    # 5. The multi-stage energy-aware controller with its energy tank.
    controller = builder.AddSystem(
        TankImpedanceController(MseaController(scenario.robot, scenario.msea))
    )
    reference = builder.AddSystem(Sine(amplitude=2.0, frequency=1.0, phase=0.0, size=1))

    builder.Connect(estimator.GetOutputPort("estimate"), fsm.GetInputPort("perception"))
    builder.Connect(scene.robot_state_output_port, fsm.GetInputPort("robot_state"))
    builder.Connect(
        controller.GetOutputPort("applied_force_N"), fsm.GetInputPort("control_force_N")
    )
    builder.Connect(scene.interaction_force_output_port, fsm.GetInputPort("interaction_force_N"))
    builder.Connect(scene.robot_state_output_port, controller.GetInputPort("robot_state"))
    builder.Connect(reference.get_output_port(0), controller.GetInputPort("reference_position_m"))
    builder.Connect(fsm.GetOutputPort("stage"), controller.GetInputPort("stage"))
    builder.Connect(
        fsm.GetOutputPort("available_distance_m"), controller.GetInputPort("available_distance_m")
    )
    builder.Connect(controller.GetOutputPort("force_N"), scene.robot_actuation_input_port)

    force_log = LogVectorOutput(scene.interaction_force_output_port, builder, 1e-3)
    telemetry_log = LogVectorOutput(controller.GetOutputPort("telemetry"), builder, 1e-3)

    # 6. Optional: Meshcat with the safety bubbles coloured by stage.
    meshcat = None
    if args.meshcat:
        from pydrake.geometry import Meshcat

        from msea_drake.diagrams.visualization import add_visualization

        meshcat = Meshcat()
        add_visualization(builder, scene, fsm, controller, scenario, meshcat)
        print(f"Meshcat: {meshcat.web_url()}")

    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(args.seed))
    scene.set_initial_state(context)
    if meshcat is not None:
        simulator.set_target_realtime_rate(1.0)
    simulator.AdvanceTo(duration_s)

    forces = force_log.FindLog(context).data()[0]
    # The telemetry is latched: sample i holds tick i - 1 (sample 0: none).
    telemetry = telemetry_log.FindLog(context).data()[:, 1:]
    stage = telemetry[TELEMETRY_FIELDS.index("applied_stage")]
    tank = telemetry[TELEMETRY_FIELDS.index("tank_energy_J")]
    print(f"simulated {duration_s:.3f} s")
    print(f"peak |F_I|      = {abs(forces).max():.2f} N")
    print(f"stage switches  = {int((stage[1:] != stage[:-1]).sum())}")
    print(f"min tank energy = {tank.min():.3f} J")


if __name__ == "__main__":
    main()
