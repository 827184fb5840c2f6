"""Meshcat wiring: robot and obstacle geometry, bubbles, stage and energies.

``add_visualization`` adds to a one-DOF diagram:

- Drake's ``MeshcatVisualizer`` for the plant's geometry (robot sphere and
  obstacle cube under ``/drake/visualizer/...``), and
- a :class:`msea_drake.systems.bubble_visualizer.BubbleVisualizer` under
  ``/msea/...``: the robot's braking bubble d_R ahead of x_R, the obstacle's
  bubble d_O in front of x_O, both coloured by the applied stage (green I,
  yellow II, red III; grey-blue for IC and SEA), bars for E_tot and the tank
  energy, an arrow for the interaction force F_I and a legend saying so,
- and a camera that frames all of it (``frame_camera``).

Both publish at the same period, so a recording (``simulate(record=True)``)
holds every frame of both and ``Meshcat.StaticHtml()`` replays it offline.
"""

import math

from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.systems.primitives import Demultiplexer

from msea_drake.systems.bubble_visualizer import BubbleVisualizer, BubbleVisualizerParams
from msea_drake.systems.controller import TELEMETRY_FIELDS
from msea_drake.systems.stage_fsm import METRIC_FIELDS

#: Scene layout (world frame, m). The bodies occupy z in [-0.5, 0.5] (robot
#: sphere of radius 0.5, 1 m obstacle cube) and x in about [-3, 4.5] over the
#: paper run. The bubbles are drawn at the bodies' height; above them are the
#: force arrow, the two energy bars (growing to the right, face-on to the
#: camera, so no perspective tilt) and, on top, the legend.
BUBBLE_HALF_WIDTH_M = 0.4
ARROW_HEIGHT_M = 0.75
ENERGY_BAR_FOOT_M = (-1.2, 0.0, 1.3)
BAR_LENGTH_M = 3.0
LEGEND_ORIGIN_M = (-2.6, 0.0, 1.6)
LEGEND_WIDTH_M = 6.6
#: The force arrow: 1 m per 12.5 N, so the ~10 N MSEA peak is 0.8 m long and
#: IC's ~25 N peak 2 m (clipped at 3 m).
FORCE_SCALE_M_PER_N = 0.08
#: Camera: a 40 degree vertical field of view (less perspective distortion
#: than Meshcat's 75 degrees) looking from -y and 10 degrees above, at the
#: middle of the action, far enough to see x in [-3.6, 5] at a 4:3 aspect.
CAMERA_FOV_DEG = 40.0
CAMERA_TARGET_M = (0.75, 0.0, 1.3)
CAMERA_DISTANCE_M = 8.6
CAMERA_ELEVATION_DEG = 10.0


def camera_position_m() -> list[float]:
    """Where the default camera sits (world frame, m)."""
    elevation = math.radians(CAMERA_ELEVATION_DEG)
    x, y, z = CAMERA_TARGET_M
    return [
        x,
        y - CAMERA_DISTANCE_M * math.cos(elevation),
        z + CAMERA_DISTANCE_M * math.sin(elevation),
    ]


def frame_camera(meshcat) -> None:
    """Points Meshcat's default camera at the one-DOF scene (see the constants)."""
    meshcat.SetCamera(Meshcat.PerspectiveCamera(fov=CAMERA_FOV_DEG))
    meshcat.SetCameraPose(
        camera_in_world=camera_position_m(), target_in_world=list(CAMERA_TARGET_M)
    )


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
                # Translucent box segments at the bodies' height: the robot
                # bubble in front of the sphere, the obstacle's in front of
                # the cube's face.
                axis_z_m=0.0,
                bubble_shape="box",
                bubble_radius_m=BUBBLE_HALF_WIDTH_M,
                bubble_alpha=0.4,
                arrow_height_m=ARROW_HEIGHT_M,
                force_scale_m_per_N=FORCE_SCALE_M_PER_N,
                max_arrow_length_m=3.0,
                arrow_radius_m=0.035,
                bar_axis="x",
                bar_height_m=BAR_LENGTH_M,
                bar_width_m=0.12,
                max_bar_ratio=1.3,
                indicator_origin_m=ENERGY_BAR_FOOT_M,
                energy_reference_J=scenario.msea.max_energy_J,
                tank_reference_J=scenario.msea.initial_tank_energy_J,
                energy_label="$E_{tot}$",
                tank_label="tank $H$",
                label_width_m=1.4,
                energy_reference_label="E_{max}",
                tank_reference_label="H(0)",
                legend_origin_m=LEGEND_ORIGIN_M,
                legend_width_m=LEGEND_WIDTH_M,
                legend_row_height_m=0.36,
            ),
        ),
    )
    frame_camera(meshcat)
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
