"""``add_msea_stack``: sensor -> estimator -> FSM -> controller, for any scene.

The stack is the same on every scene (a scene: see "What a scene offers" below)::

    SceneGraph -> RangeSensor (N obstacles, seeded noise and dropout)
               -> PerceptionEstimator (one eq. (11) window per obstacle)
    estimates, contact axes, approach accelerations, |F_I|
               -> StageFsm (eq. (7) per obstacle, the critical one, Remark 8)
    contact axes, FSM decision -> TankImpedanceController -> scene actuation

Only the scene's projection (``add_contact_axes``,
``add_approach_acceleration``, ``connect_actuation``) differs between the
slider and an arm. IC, SEA and MSEA use the identical stack: only the
controller's law differs (IC and SEA ignore the stage).

What a scene offers
-------------------
A scene is the physical world and the task: a MultibodyPlant with the robot
and N obstacles, their driven paths, the robot's reference, and the
projection of the robot's state on each obstacle's contact axis (an arm is
"another scene plus a projection"). The paper's slider
(``msea_drake.scenes.slider.world.SliderScene``) and the arm
(``msea_drake.scenes.arm.diagram.ArmMseaScene``) offer:

- ``plant``: the finalized MultibodyPlant (discrete, one step per control
  period); ``scene_graph``: its SceneGraph (the range sensor queries it);
  ``robot_model``: the robot's model instance;
- ``robot_actuation_input_port`` (left unconnected by the scene:
  ``connect_actuation`` wires it), ``robot_state_output_port``,
  ``contact_results_output_port``;
- ``interaction_force_output_port``: the contact force on the robot whose
  magnitude decides Stage III (N, any size: the FSM takes its norm; the
  slider's is the scalar F_I, the arm's a world vector);
- ``robot_geometry_ids``: the robot's collision GeometryIds (tuple);
  ``obstacles``: N >= 1 ``msea_drake.diagrams.scene_types.SceneObstacle``;
- optional ``actuator_force_limit_N`` (N): the limit of an actuator that
  applies the controller's force along u directly (the slider's F_m); the
  controller then clamps its ``force_N`` to it whatever the F_m,u of its
  input (``TankImpedanceController``'s ``max_force_N``). A scene that maps
  the force to several actuators (an arm) clamps their efforts itself;
- ``set_initial_state(root_context)``: writes its initial state;
- ``add_contact_axes(builder, range_sensor) -> OutputPort``: N rows of
  ``msea_drake.core.axis.AXIS_FIELDS``; it must not depend on the actuation
  input (no algebraic loop with the controller): use the plant state, the
  reference and the sensor's held geometry;
- ``add_approach_acceleration(builder, controller) -> OutputPort``: the
  robot's acceleration along each axis (N, m/s^2); the
  TankImpedanceController's ``applied_force_N`` (held since the last tick, a
  state output) allows a model-based estimate (eq. 1);
- ``connect_actuation(builder, controller, fsm)``: maps the controller's
  ``force_N`` along the critical axis (and its latched ``telemetry``, k and
  b) to actuation; the StageFsm's ``decision`` port names the critical
  obstacle (a scene with several axes needs it to know which axis).
"""

import dataclasses

from pydrake.systems.framework import DiagramBuilder, OutputPort

from msea_drake.stack_config import StackConfig
from msea_drake.systems.controller import TankImpedanceController
from msea_drake.systems.perception import PerceptionEstimator
from msea_drake.systems.range_sensor import RangeSensor, add_range_sensor
from msea_drake.systems.stage_fsm import StageFsm


@dataclasses.dataclass(frozen=True)
class MseaStack:
    """Handles to the systems ``add_msea_stack`` added.

    Attributes:
        sensor: the RangeSensor (N channels).
        estimator: the PerceptionEstimator.
        fsm: the StageFsm.
        controller: the TankImpedanceController.
        contact_axes_output_port: the scene's projection (N rows of
            ``msea_drake.core.axis.AXIS_FIELDS``).
        approach_acceleration_output_port: the robot's acceleration along
            each axis (m/s^2).
    """

    sensor: RangeSensor
    estimator: PerceptionEstimator
    fsm: StageFsm
    controller: TankImpedanceController
    contact_axes_output_port: OutputPort
    approach_acceleration_output_port: OutputPort


#: The keys of :func:`input_fault_counts`, each a count over the run.
INPUT_FAULT_FIELDS = ("range_samples", "force_ticks", "controller_ticks")


def input_fault_counts(stack: MseaStack, root_context) -> dict:
    """A run's measurements and inputs out of their physical range (issue 25).

    Read from the counters the stack's systems keep in the Context (the
    summary's ``input_faults``; docs/reliability.md, "The safe side under
    garbage"):

    - ``range_samples``: range readings out of the sensor's range
      (PerceptionEstimator ``num_measurements_out_of_range``, all obstacles);
    - ``force_ticks``: ticks whose |F_I| was out of the force sensor's range
      (StageFsm ``num_measurements_out_of_range``);
    - ``controller_ticks``: ticks whose contact-axis row the controller could
      not use as it came (TankImpedanceController ``num_input_faults``).

    A system without its counter (e.g. a ``FloorSystem`` stand-in) counts 0.
    """
    counters = (
        (stack.estimator, "num_measurements_out_of_range"),
        (stack.fsm, "num_measurements_out_of_range"),
        (stack.controller, "num_input_faults"),
    )
    return {
        key: (getattr(system, name)(root_context) if hasattr(system, name) else 0)
        for key, (system, name) in zip(INPUT_FAULT_FIELDS, counters, strict=True)
    }


def association_period_s(stack: StackConfig) -> float | None:
    """The RangeSensor's closest-pair association period of a stack (s).

    ``sensor.closest_pair_search`` "sensor_period": T_s; "every_tick": None.
    """
    if stack.sensor.closest_pair_search == "every_tick":
        return None
    return stack.estimator.sample_period_s


def add_scenario_range_sensor(builder: DiagramBuilder, scene, stack: StackConfig) -> RangeSensor:
    """``add_range_sensor`` with the stack's noise, dropout, T_s and pair search.

    The stack and the matched C++ baselines use it, so their sensors agree.
    With ``sensor.kind`` "depth_camera" it is the rendered depth camera of
    ``msea_drake.systems.depth_range_sensor`` instead (same ports).
    """
    if stack.sensor.kind == "depth_camera":
        from msea_drake.systems.depth_range_sensor import add_depth_range_sensor

        return add_depth_range_sensor(builder, scene, stack)
    return add_range_sensor(
        builder,
        scene,
        sigma_m=stack.sensor.noise_sigma_m,
        sample_period_s=stack.estimator.sample_period_s,
        dropout_probability=stack.sensor.dropout_probability,
        association_period_s=association_period_s(stack),
    )


def add_msea_stack(
    builder: DiagramBuilder,
    scene,
    stack: StackConfig,
    controller_name: str,
    *,
    wrap_system=None,
    sensor=None,
) -> MseaStack:
    """Adds and wires the perception, FSM and controller for one controller.

    Args:
        builder: the builder that already holds ``scene``.
        scene: a scene (module doc, "What a scene offers").
        stack: what the stack reads (a scene scenario's ``stack_config()``):
            sensor, estimator, bubbles, switching and controller parameters.
        controller_name: a row of the controller table
            (``msea_drake.controllers.registry``).
        wrap_system: None, or ``wrap_system(system) -> system`` applied to
            the estimator, the FSM and the controller before they are added
            (``msea_drake.diagrams.floor.FloorSystem`` builds the speed
            benchmarks' Python floor this way).
        sensor: None (the stack adds the scenario's range sensor to the
            scene, ``add_scenario_range_sensor``), or a sensor system the
            scene already has (the arm station's: its ``range_m``,
            ``valid``, ``closest_pairs`` and optional ``bubble_shape``
            outputs).

    Returns:
        The stack's handles. The robot's actuation is connected; the
        controller's period is ``stack.robot.control_period_s``.
    """
    count = len(scene.obstacles)
    period_s = stack.robot.control_period_s
    if sensor is None:
        sensor = add_scenario_range_sensor(builder, scene, stack)
    wrap = wrap_system or (lambda system: system)
    estimator = builder.AddNamedSystem(
        "perception_estimator", wrap(PerceptionEstimator(stack.estimator, count))
    )
    fsm = builder.AddNamedSystem(
        "stage_fsm",
        wrap(
            StageFsm(
                stack.obstacle_metrics(count),
                stack.msea.switching,
                period_s,
                count,
                interaction_force_size=scene.interaction_force_output_port.size(),
                # A depth camera's perceived curvature and meeting angle (eq. 10).
                bubble_shape_input=sensor.HasOutputPort("bubble_shape"),
            )
        ),
    )
    controller = builder.AddNamedSystem(
        f"{controller_name.lower()}_controller",
        wrap(
            TankImpedanceController(
                stack.make_controller(controller_name),
                period_s,
                num_obstacles=count,
                # The actuator's force limit along u, where the scene has one
                # axis actuator (the slider's F_m); an arm clamps its torques.
                max_force_N=getattr(scene, "actuator_force_limit_N", None),
            )
        ),
    )
    axes = scene.add_contact_axes(builder, sensor)
    acceleration = scene.add_approach_acceleration(builder, controller)
    builder.Connect(sensor.GetOutputPort("range_m"), estimator.GetInputPort("range_m"))
    builder.Connect(sensor.GetOutputPort("valid"), estimator.GetInputPort("range_valid"))
    builder.Connect(estimator.GetOutputPort("estimate"), fsm.GetInputPort("perception"))
    builder.Connect(axes, fsm.GetInputPort("contact_axes"))
    builder.Connect(acceleration, fsm.GetInputPort("approach_acceleration_m_per_s2"))
    builder.Connect(scene.interaction_force_output_port, fsm.GetInputPort("interaction_force_N"))
    if sensor.HasOutputPort("bubble_shape"):
        builder.Connect(sensor.GetOutputPort("bubble_shape"), fsm.GetInputPort("bubble_shape"))
    builder.Connect(axes, controller.GetInputPort("contact_axes"))
    builder.Connect(fsm.GetOutputPort("decision"), controller.GetInputPort("decision"))
    scene.connect_actuation(builder, controller, fsm)
    return MseaStack(sensor, estimator, fsm, controller, axes, acceleration)
