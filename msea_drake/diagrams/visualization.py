"""Meshcat wiring: robot and obstacle geometry, bubbles, stage and energies.

``add_visualization`` adds to a one-DOF diagram:

- Drake's ``MeshcatVisualizer`` for the plant's geometry (robot sphere and
  obstacle cube under ``/drake/visualizer/...``), and
- a :class:`msea_drake.systems.bubble_visualizer.BubbleVisualizer` under
  ``/msea/...``: the robot's braking bubble d_R ahead of x_R, the obstacle's
  bubble d_O in front of x_O, both coloured by the applied stage (green I,
  yellow II, red III; grey-blue for IC and SEA), bars for E_tot and the tank
  energy, and an arrow for the interaction force F_I.

Both publish at the same period, so a recording (``simulate(record=True)``)
holds every frame of both and ``Meshcat.StaticHtml()`` replays it offline.
"""

from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.systems.primitives import Demultiplexer

from msea_drake.systems.bubble_visualizer import BubbleVisualizer, BubbleVisualizerParams
from msea_drake.systems.controller import TELEMETRY_FIELDS
from msea_drake.systems.stage_fsm import METRIC_FIELDS

#: World z (m) of the lane in which the bubbles are drawn.
BUBBLE_LANE_HEIGHT_M = 0.8


def _demux(builder, port, name):
    demux = builder.AddNamedSystem(name, Demultiplexer(port.size()))
    builder.Connect(port, demux.get_input_port(0))
    return demux


def add_visualization(builder, scene, fsm, controller, scenario, meshcat):
    """Adds the Meshcat visualisation of a one-DOF diagram.

    Args:
        builder: the DiagramBuilder (before Build).
        scene: the OneDofScene.
        fsm: the StageFsm.
        controller: the TankImpedanceController.
        scenario: the Scenario (energy and tank references).
        meshcat: the Meshcat to draw in.

    Returns:
        The MeshcatVisualizer (its StartRecording / PublishRecording drive the
        replay).
    """
    visualizer_params = MeshcatVisualizerParams(role=Role.kIllustration)
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder, scene.scene_graph, meshcat, visualizer_params
    )
    bubbles = builder.AddNamedSystem(
        "bubble_visualizer",
        BubbleVisualizer(
            meshcat,
            BubbleVisualizerParams(
                publish_period_s=visualizer_params.publish_period,
                # The bubbles run in a lane just above the bodies (the robot
                # sphere and the obstacle cube are 1 m tall), so neither hides
                # them; the energy and tank bars stand left of the workspace.
                axis_z_m=BUBBLE_LANE_HEIGHT_M,
                bubble_radius_m=0.22,
                indicator_origin_m=(-3.6, 0.0, -0.5),
                energy_reference_J=scenario.msea.max_energy_J,
                tank_reference_J=scenario.msea.initial_tank_energy_J,
            ),
        ),
    )
    # A side view of the x axis, wide enough for x in [-3.6, 4].
    meshcat.SetCameraPose(camera_in_world=[0.6, -4.6, 1.3], target_in_world=[0.6, 0.0, 0.3])
    robot = _demux(builder, scene.robot_state_output_port, "robot_state_demux")
    obstacle = _demux(builder, scene.obstacle_state_output_port, "obstacle_state_demux")
    metric = _demux(builder, fsm.GetOutputPort("safety_metric"), "safety_metric_demux")
    telemetry = _demux(builder, controller.GetOutputPort("telemetry"), "telemetry_demux")
    builder.Connect(robot.get_output_port(0), bubbles.GetInputPort("robot_position_m"))
    builder.Connect(obstacle.get_output_port(0), bubbles.GetInputPort("obstacle_position_m"))
    builder.Connect(
        metric.get_output_port(METRIC_FIELDS.index("braking_distance_m")),
        bubbles.GetInputPort("braking_distance_m"),
    )
    builder.Connect(
        metric.get_output_port(METRIC_FIELDS.index("obstacle_bubble_m")),
        bubbles.GetInputPort("obstacle_bubble_m"),
    )
    for field, port in (
        ("applied_stage", "stage"),
        ("tank_energy_J", "tank_energy_J"),
        ("total_energy_J", "total_energy_J"),
    ):
        builder.Connect(
            telemetry.get_output_port(TELEMETRY_FIELDS.index(field)), bubbles.GetInputPort(port)
        )
    builder.Connect(
        scene.interaction_force_output_port, bubbles.GetInputPort("interaction_force_N")
    )
    return visualizer
