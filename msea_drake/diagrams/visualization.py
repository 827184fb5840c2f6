"""Meshcat wiring: robot and obstacle geometry, bubbles, stage and energies.

``add_visualization`` adds to a one-DOF diagram:

- Drake's ``MeshcatVisualizer`` for the plant's geometry (robot sphere and
  obstacle cube under ``/drake/visualizer/...``), and
- a :class:`msea_drake.systems.bubble_visualizer.BubbleVisualizer` under
  ``/msea/...``: the robot's braking bubble d_R ahead of its closest point,
  the obstacle's bubble d_O in front of its own, both along the range
  sensor's contact normal u (+x on the slider) and coloured by the applied
  stage (green I, yellow II, red III; grey-blue for IC and SEA), bars for
  E_tot and the tank energy, an arrow for the interaction force F_I and a
  legend saying so,
- and a camera that frames all of it (``frame_camera``).

``add_bubble_visualizer`` wires a BubbleVisualizer from ports only (the
sensor's witness points and normal, the FSM's metric and critical obstacle,
the controller's telemetry, F_I), so any scene with the MSEA stack can use
it; ``add_stack_bubble_visualizer`` takes those ports from an ``MseaStack``.

Both publish at the same period, so a recording (``simulate(record=True)``)
holds every frame of both and ``Meshcat.StaticHtml()`` replays it offline.
"""

import math

from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.systems.framework import DiagramBuilder, OutputPort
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


# Telemetry fields and the BubbleVisualizer ports they drive.
_TELEMETRY_TO_BUBBLES = (
    ("applied_stage", "stage"),
    ("tank_energy_J", "tank_energy_J"),
    ("total_energy_J", "total_energy_J"),
)


def _connect_metric_and_telemetry(builder, bubbles, safety_metric, telemetry, prefix):
    """d_R and d_O from the FSM's metric, stage and energies from the telemetry."""
    if safety_metric is not None:
        metric = _demux(builder, safety_metric, f"{prefix}safety_metric_demux")
        for field in ("braking_distance_m", "obstacle_bubble_m"):
            builder.Connect(
                metric.get_output_port(METRIC_FIELDS.index(field)), bubbles.GetInputPort(field)
            )
    if telemetry is not None:
        demux = _demux(builder, telemetry, f"{prefix}telemetry_demux")
        for field, port in _TELEMETRY_TO_BUBBLES:
            builder.Connect(
                demux.get_output_port(TELEMETRY_FIELDS.index(field)), bubbles.GetInputPort(port)
            )


def add_bubble_visualizer(
    builder: DiagramBuilder,
    meshcat: Meshcat,
    params: BubbleVisualizerParams,
    *,
    robot_witness_W: OutputPort,
    obstacle_witness_W: OutputPort,
    contact_normal_W: OutputPort,
    critical_obstacle: OutputPort | None = None,
    safety_metric: OutputPort | None = None,
    telemetry: OutputPort | None = None,
    interaction_force_N: OutputPort | None = None,
    name: str = "bubble_visualizer",
) -> BubbleVisualizer:
    """Adds a BubbleVisualizer drawing along each obstacle's contact normal.

    The bubbles start at the witness points of the critical obstacle and lie
    along its normal u, so the same call serves the slider (u = +x) and an
    arm. Unconnected optional ports hide what they draw (see
    ``BubbleVisualizer``).

    Args:
        builder: the DiagramBuilder (before Build).
        meshcat: the Meshcat to draw in.
        params: appearance and placement (bars, legend, arrow scale).
        robot_witness_W: the RangeSensor's ``robot_witness_W`` (3 N).
        obstacle_witness_W: its ``obstacle_witness_W`` (3 N).
        contact_normal_W: its ``contact_normal_W`` (3 N).
        critical_obstacle: the StageFsm's ``critical_obstacle`` (which row).
        safety_metric: the StageFsm's ``safety_metric`` (``METRIC_FIELDS``:
            d_R and d_O are drawn).
        telemetry: the controller's ``telemetry`` (``TELEMETRY_FIELDS``:
            stage colour, E_tot and tank bars).
        interaction_force_N: F_I (N) along u, for the arrow.
        name: the system's name (its demultiplexers get it as a prefix).

    Returns:
        The BubbleVisualizer.
    """
    count, remainder = divmod(robot_witness_W.size(), 3)
    if remainder or count < 1:
        raise ValueError(
            f"robot_witness_W.size() = {robot_witness_W.size()} is not allowed: it must be "
            "3 N with N >= 1 (one witness point per obstacle)"
        )
    bubbles = builder.AddNamedSystem(name, BubbleVisualizer(meshcat, params, num_obstacles=count))
    builder.Connect(robot_witness_W, bubbles.GetInputPort("robot_witness_W"))
    builder.Connect(obstacle_witness_W, bubbles.GetInputPort("obstacle_witness_W"))
    builder.Connect(contact_normal_W, bubbles.GetInputPort("contact_normal_W"))
    if critical_obstacle is not None:
        builder.Connect(critical_obstacle, bubbles.GetInputPort("critical_obstacle"))
    _connect_metric_and_telemetry(builder, bubbles, safety_metric, telemetry, f"{name}_")
    if interaction_force_N is not None:
        builder.Connect(interaction_force_N, bubbles.GetInputPort("interaction_force_N"))
    return bubbles


def add_stack_bubble_visualizer(
    builder: DiagramBuilder,
    scene,
    stack,
    meshcat: Meshcat,
    params: BubbleVisualizerParams,
    *,
    name: str = "bubble_visualizer",
) -> BubbleVisualizer:
    """``add_bubble_visualizer`` with the ports of an ``add_msea_stack`` result.

    Args:
        builder: the DiagramBuilder holding ``scene`` and ``stack``.
        scene: a scene of ``msea_drake.diagrams.msea_stack`` (its
            ``interaction_force_output_port`` feeds the arrow).
        stack: the ``MseaStack`` (sensor, FSM and controller ports).
        meshcat: the Meshcat to draw in.
        params: appearance and placement.
        name: the system's name.

    Returns:
        The BubbleVisualizer.
    """
    sensor = stack.sensor
    return add_bubble_visualizer(
        builder,
        meshcat,
        params,
        robot_witness_W=sensor.GetOutputPort("robot_witness_W"),
        obstacle_witness_W=sensor.GetOutputPort("obstacle_witness_W"),
        contact_normal_W=sensor.GetOutputPort("contact_normal_W"),
        critical_obstacle=stack.fsm.GetOutputPort("critical_obstacle"),
        safety_metric=stack.fsm.GetOutputPort("safety_metric"),
        telemetry=stack.controller.GetOutputPort("telemetry"),
        interaction_force_N=scene.interaction_force_output_port,
        name=name,
    )


def slider_bubble_params(scenario, publish_period_s: float) -> BubbleVisualizerParams:
    """The one-DOF scene's layout (see the module constants).

    Args:
        scenario: the Scenario (E_max and H(0) are the bars' references).
        publish_period_s: the MeshcatVisualizer's publish period (s).

    Returns:
        The BubbleVisualizerParams.
    """
    return BubbleVisualizerParams(
        publish_period_s=publish_period_s,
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
    )


def add_visualization(builder, scene, fsm, controller, scenario, meshcat, *, sensor=None):
    """Adds the Meshcat visualisation of a one-DOF diagram.

    Args:
        builder: the DiagramBuilder (before Build).
        scene: the SliderScene.
        fsm: the StageFsm.
        controller: the TankImpedanceController.
        scenario: the Scenario (energy and tank references).
        meshcat: the Meshcat to draw in.
        sensor: the RangeSensor: the bubbles are drawn along its contact
            normal from its witness points. None: along x from the robot's
            and the obstacle's positions (the same picture on the slider).

    Returns:
        The MeshcatVisualizer (its StartRecording / PublishRecording drive the
        replay).
    """
    visualizer_params = MeshcatVisualizerParams(role=Role.kIllustration)
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder, scene.scene_graph, meshcat, visualizer_params
    )
    params = slider_bubble_params(scenario, visualizer_params.publish_period)
    frame_camera(meshcat)
    if sensor is not None:
        add_bubble_visualizer(
            builder,
            meshcat,
            params,
            robot_witness_W=sensor.GetOutputPort("robot_witness_W"),
            obstacle_witness_W=sensor.GetOutputPort("obstacle_witness_W"),
            contact_normal_W=sensor.GetOutputPort("contact_normal_W"),
            critical_obstacle=fsm.GetOutputPort("critical_obstacle"),
            safety_metric=fsm.GetOutputPort("safety_metric"),
            telemetry=controller.GetOutputPort("telemetry"),
            interaction_force_N=scene.interaction_force_output_port,
        )
        return visualizer
    bubbles = builder.AddNamedSystem("bubble_visualizer", BubbleVisualizer(meshcat, params))
    robot = _demux(builder, scene.robot_state_output_port, "robot_state_demux")
    obstacle = _demux(builder, scene.obstacle_state_output_port, "obstacle_state_demux")
    builder.Connect(robot.get_output_port(0), bubbles.GetInputPort("robot_position_m"))
    builder.Connect(obstacle.get_output_port(0), bubbles.GetInputPort("obstacle_position_m"))
    _connect_metric_and_telemetry(
        builder,
        bubbles,
        fsm.GetOutputPort("safety_metric"),
        controller.GetOutputPort("telemetry"),
        "",
    )
    builder.Connect(
        scene.interaction_force_output_port, bubbles.GetInputPort("interaction_force_N")
    )
    return visualizer
