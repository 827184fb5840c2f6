"""The arm scene in Meshcat: geometry, contact forces, bubbles, legend and point cloud.

:func:`add_arm_visualization` is what ``build_arm_diagram(..., meshcat=m)``
adds (so ``msea-drake view arm`` and the recorded ``replay.html`` show the
same scene):

- Drake's ``MeshcatVisualizer`` (illustration geometry under
  ``/drake/visualizer``: the robot, the table, the person's skin-coloured
  parts ``human_<name>``);
- Drake's ``ContactVisualizer`` (``/drake/contact_forces``): one arrow per
  contact, force and moment, in the colours of :data:`CONTACT_FORCE_RGBA`
  and :data:`CONTACT_MOMENT_RGBA`, 1 m per :data:`NEWTONS_PER_M` N;
- the :class:`~msea_drake.systems.arm_bubble_visualizer.ArmBubbleVisualizer`
  (``/msea/arm``): the critical obstacle's bubbles along u in stage colours
  and a legend facing the camera;
- with ``sensor.kind: depth_camera``, the
  :class:`~msea_drake.perception.cloud_visualizer.PointCloudVisualizer`
  (``/msea/camera``, the system ``camera_cloud``): the depth camera's person
  points coloured by part and its frustum (a second view of what the stack
  perceives);
- a camera that frames the robot and the person
  (``msea_drake.scenes.arm.scene_framing``: :func:`scenario_framing` is it
  for a scenario alone, with this module's legend); the replay turns it onto
  the first contact once its run is recorded
  (``msea_drake.scenes.arm.contact_framing.frame_first_contact``).
"""

from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Rgba, Role
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams

from msea_drake.scenes.arm.scene_framing import SceneFraming, frame_scene, frame_view
from msea_drake.systems.arm_bubble_visualizer import (
    ArmBubbleVisualizer,
    arm_legend_png,
    arm_legend_rows,
)
from msea_drake.systems.meshcat_text import png_size_px

#: Publish period of every visualizer (s): 32 frames per simulated second.
PUBLISH_PERIOD_S = 1.0 / 32.0
#: Contact arrows: 1 m per 100 N, so MSEA's ~20 N peak on the Panda is a
#: 0.2 m arrow and IC's ~70 N 0.7 m (at 200 N/m MSEA's was 1 cm beyond the
#: capsules it starts between).
NEWTONS_PER_M = 100.0
NEWTON_METERS_PER_M = 3.0
#: Arrow shaft radius (m): Drake's default 2 mm is a hairline at the framing.
CONTACT_ARROW_RADIUS_M = 0.004
#: The slider's near-black force arrow; point and hydroelastic contacts alike
#: (Drake's defaults, green and red, read as the Stage I and III bubbles).
CONTACT_FORCE_RGBA = (0.05, 0.05, 0.05, 1.0)
CONTACT_MOMENT_RGBA = (0.55, 0.15, 0.75, 1.0)
#: The name of the depth camera's point-cloud visualizer in the diagram.
CLOUD_SYSTEM_NAME = "camera_cloud"
#: The name of the bubbles' (and the legend's) visualizer in the diagram.
BUBBLES_SYSTEM_NAME = "arm_bubbles"


def scenario_framing(scenario, contact_model: str | None = None) -> SceneFraming:
    """:func:`frame_scene` for a scenario alone (builds its scene, no Meshcat).

    What ``build_arm_diagram(scenario, ..., meshcat=m)`` sets, for checks.
    """
    from pydrake.systems.framework import DiagramBuilder

    from msea_drake.scenes.arm.scene_config import scene_config
    from msea_drake.scenes.arm.world import add_arm_scene

    config = scene_config(scenario, contact_model)
    arm = add_arm_scene(DiagramBuilder(), config)
    return frame_scene(scenario.reference, config, arm.plant, arm.robot_model, legend_aspect())


def legend_aspect() -> float:
    """The arm legend's height / width (the legend :func:`add_arm_visualization` draws)."""
    png = arm_legend_png(
        arm_legend_rows(NEWTONS_PER_M, CONTACT_FORCE_RGBA[:3], CONTACT_MOMENT_RGBA[:3])
    )
    width_px, height_px = png_size_px(png)
    return height_px / width_px


def add_arm_visualization(builder, reference, config, arm, stack, task, meshcat: Meshcat):
    """Adds the arm's Meshcat visualisation (module doc) to an unbuilt diagram.

    Args:
        builder: the DiagramBuilder.
        reference: the TCP's CartesianReference (its sweep, for the camera).
        config: the scene's ArmSceneConfig (the robot's base, the person's
            parts and path).
        arm: the ArmScene (plant, scene graph, robot model, obstacles).
        stack: the MSEA stack's handles (sensor, FSM, controller).
        task: the ArmTaskController.
        meshcat: where to draw.

    Returns:
        (the MeshcatVisualizer, the ArmBubbleVisualizer, the CameraView).
    """
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder,
        arm.scene_graph,
        meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration, publish_period=PUBLISH_PERIOD_S),
    )
    ContactVisualizer.AddToBuilder(
        builder,
        arm.plant,
        meshcat,
        ContactVisualizerParams(
            publish_period=PUBLISH_PERIOD_S,
            color=Rgba(*CONTACT_FORCE_RGBA),
            hydro_force_color=Rgba(*CONTACT_FORCE_RGBA),
            hydro_moment_color=Rgba(*CONTACT_MOMENT_RGBA),
            newtons_per_meter=NEWTONS_PER_M,
            newton_meters_per_meter=NEWTON_METERS_PER_M,
            radius=CONTACT_ARROW_RADIUS_M,
        ),
    )
    bubbles = ArmBubbleVisualizer(
        meshcat,
        len(arm.obstacles),
        publish_period_s=PUBLISH_PERIOD_S,
        newtons_per_m=NEWTONS_PER_M,
        force_rgb=CONTACT_FORCE_RGBA[:3],
        moment_rgb=CONTACT_MOMENT_RGBA[:3],
    )
    framing = frame_scene(reference, config, arm.plant, arm.robot_model, bubbles.legend_aspect())
    bubbles.set_legend_pose(framing.legend_pose, framing.legend_width_m)
    frame_view(meshcat, framing.view)
    builder.AddNamedSystem(BUBBLES_SYSTEM_NAME, bubbles)
    builder.Connect(task.GetOutputPort("task_telemetry"), bubbles.GetInputPort("task_telemetry"))
    builder.Connect(
        stack.sensor.GetOutputPort("obstacle_witness_W"),
        bubbles.GetInputPort("obstacle_witness_W"),
    )
    builder.Connect(stack.fsm.GetOutputPort("decision"), bubbles.GetInputPort("decision"))
    builder.Connect(stack.controller.GetOutputPort("telemetry"), bubbles.GetInputPort("telemetry"))
    if stack.sensor.HasOutputPort("point_cloud"):
        add_point_cloud_visualization(builder, stack.sensor, meshcat)
    return visualizer, bubbles, framing.view


def add_point_cloud_visualization(builder, sensor, meshcat: Meshcat):
    """Adds the depth camera's point cloud and frustum (``/msea/camera``).

    Args:
        builder: the DiagramBuilder holding ``sensor``.
        sensor: a ``DepthRangeSensor`` (its ``point_cloud`` port, camera and pose).
        meshcat: where to draw.

    Returns:
        The PointCloudVisualizer (named :data:`CLOUD_SYSTEM_NAME`).
    """
    from msea_drake.perception.cloud_visualizer import PointCloudVisualizer

    cloud = builder.AddNamedSystem(
        CLOUD_SYSTEM_NAME,
        PointCloudVisualizer(
            meshcat,
            sensor.camera,
            sensor.X_WC,
            publish_period_s=PUBLISH_PERIOD_S,
            max_points_per_frame=sensor.camera.max_points_per_part,
        ),
    )
    builder.Connect(sensor.GetOutputPort("point_cloud"), cloud.GetInputPort("point_cloud"))
    return cloud
