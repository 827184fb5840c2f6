"""Builds the Section V diagram: 1-DOF arm, moving obstacle, sensor, controller.

``build_slider_diagram(scenario, MSEA)`` adds the slider scene
(``msea_drake.scenes.slider.world``: plant, obstacles and their paths,
x_V(t), point or hydroelastic contact) and the MSEA stack
(``msea_drake.diagrams.msea_stack.add_msea_stack``)::

    obstacle paths -> plant (robot + obstacles) -> SceneGraph
    SceneGraph -> RangeSensor (+ seeded noise) -> PerceptionEstimator
    estimates, contact axes, accelerations, F_I -> StageFsm (eq. 7, Remark 8)
    contact axes (x_R, xdot_R, x_V, m_R, F_m), decision
        -> TankImpedanceController -> plant

IC, SEA and MSEA use the identical diagram; only the controller's law
differs. Loggers record everything the figures and ``metrics`` need.
"""

import dataclasses
import time

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource,
    LogVectorOutput,
    VectorLogSink,
)

from msea_drake.diagrams.msea_stack import (
    MseaStack,
    add_msea_stack,
    add_scenario_range_sensor,
    input_fault_counts,
)
from msea_drake.diagrams.run import align_latched, finish_recording, start_run
from msea_drake.scenes.slider.scenario import Scenario
from msea_drake.scenes.slider.world import (
    SliderObstacle,
    SliderScene,
    SliderSceneConfig,
    add_slider_scene,
)
from msea_drake.systems.controller import TELEMETRY_FIELDS, TankImpedanceController
from msea_drake.systems.perception import ESTIMATE_FIELDS, PerceptionEstimator
from msea_drake.systems.stage_fsm import DECISION_FIELDS, METRIC_FIELDS, StageFsm


@dataclasses.dataclass
class SliderDiagram:
    """A built diagram and the handles to run and read it.

    Attributes:
        diagram: the Diagram.
        scenario: the scenario it was built from.
        controller_name: one of ``CONTROLLER_NAMES`` (the controller table's
            rows the slider runs, ``msea_drake.controllers.registry``).
        scene: plant, scene graph and their ports.
        controller: the TankImpedanceController.
        fsm: the StageFsm.
        estimator: the PerceptionEstimator.
        stack: every handle of the MSEA stack (sensor, axes, ...).
        loggers: VectorLogSinks by name (see ``RunLog``).
        visualizer: the MeshcatVisualizer, or None without Meshcat.
        meshcat: the Meshcat instance, or None.
    """

    diagram: Diagram
    scenario: Scenario
    controller_name: str
    scene: SliderScene
    controller: TankImpedanceController
    fsm: StageFsm
    estimator: PerceptionEstimator
    stack: MseaStack
    loggers: dict[str, VectorLogSink]
    visualizer: object | None = None
    meshcat: Meshcat | None = None


@dataclasses.dataclass
class RunLog:
    """Logged signals of one run.

    Arrays have one entry per control-period log time ``time_s``, except
    ``range_m`` and ``estimate``, logged at the sensor times ``sensor_time_s``.
    ``input_faults`` holds the run's counts of measurements and inputs out of
    range (``msea_drake.diagrams.msea_stack.input_fault_counts``).
    """

    controller_name: str
    time_s: np.ndarray
    robot_position_m: np.ndarray
    robot_velocity_m_per_s: np.ndarray
    reference_position_m: np.ndarray
    obstacle_position_m: np.ndarray
    interaction_force_N: np.ndarray
    telemetry: dict[str, np.ndarray]
    metric: dict[str, np.ndarray]
    sensor_time_s: np.ndarray
    range_m: np.ndarray
    estimate: dict[str, np.ndarray]
    fsm_stage: np.ndarray
    wall_time_s: float
    input_faults: dict = dataclasses.field(default_factory=dict)


#: Where the metric starts in the FSM's ``decision`` vector.
_METRIC_OFFSET = DECISION_FIELDS.index(METRIC_FIELDS[0])


def scene_config(scenario: Scenario) -> SliderSceneConfig:
    """The SliderSceneConfig of a scenario."""
    return SliderSceneConfig(
        robot_mass_kg=scenario.robot.mass_kg,
        max_force_N=scenario.robot.max_force_N,
        contact_stiffness_N_per_m=scenario.contact.stiffness_N_per_m,
        contact_dissipation_s_per_m=scenario.contact.dissipation_s_per_m,
        contact_model=scenario.contact.contact_model,
        discrete_contact_approximation=scenario.contact.discrete_contact_approximation,
        hydroelastic_modulus_Pa=scenario.contact.hydroelastic_modulus_Pa,
        plant_time_step_s=scenario.contact.plant_time_step_s,
        robot_initial_position_m=scenario.robot_initial_position_m,
        obstacle_mass_kg=scenario.obstacle.mass_kg,
        obstacle_path=scenario.obstacle.path,
        extra_obstacles=tuple(
            SliderObstacle(extra.path, extra.mass_kg) for extra in scenario.extra_obstacles
        ),
        reference=scenario.reference,
    )


def _add_loggers(builder, scene, stack_ports: dict, log_period_s: float):
    """The loggers every diagram of this module has (the same in the baseline)."""
    ports = {
        "robot_state": (scene.robot_state_output_port, log_period_s),
        "obstacle_state": (scene.obstacle_state_output_port, log_period_s),
        "interaction_force": (scene.interaction_force_output_port, log_period_s),
        "reference": (scene.reference_output_port, log_period_s),
        **stack_ports,
    }
    loggers = {}
    for name, (port, period_s) in ports.items():
        loggers[name] = LogVectorOutput(port, builder, period_s)
        loggers[name].set_name(f"log_{name}")
    return loggers


def build_slider_diagram(
    scenario: Scenario,
    controller_name: str,
    *,
    meshcat: Meshcat | None = None,
    log_period_s: float | None = None,
    wrap_system=None,
) -> SliderDiagram:
    """Builds the diagram for one controller.

    Args:
        scenario: the experiment.
        controller_name: one of ``CONTROLLER_NAMES`` (the controller table's
            rows the slider runs, ``msea_drake.controllers.registry``).
        meshcat: optional Meshcat to visualise in (robot, obstacle, contact
            force, safety bubbles, stage colours).
        log_period_s: logger period (s); default the control period.
        wrap_system: passed to ``add_msea_stack`` (the speed benchmark's
            Python floor: ``msea_drake.diagrams.floor.FloorSystem``).

    Returns:
        The diagram and its handles.
    """
    period_s = scenario.robot.control_period_s
    log_period_s = period_s if log_period_s is None else log_period_s
    sensor_period_s = scenario.estimator.sample_period_s

    builder = DiagramBuilder()
    scene = add_slider_scene(builder, scene_config(scenario))
    stack = add_msea_stack(
        builder, scene, scenario.stack_config(), controller_name, wrap_system=wrap_system
    )
    loggers = _add_loggers(
        builder,
        scene,
        {
            # The sensor and the estimate change only at multiples of T_s.
            "range": (stack.sensor.GetOutputPort("range_m"), sensor_period_s),
            "telemetry": (stack.controller.GetOutputPort("telemetry"), log_period_s),
            # The FSM's held decision (stage, critical obstacle, metric) as
            # one state output port: no Python call per logged sample.
            "decision": (stack.fsm.GetOutputPort("decision"), log_period_s),
            "estimate": (stack.estimator.GetOutputPort("estimate"), sensor_period_s),
        },
        log_period_s,
    )

    visualizer = None
    if meshcat is not None:
        from msea_drake.diagrams.visualization import add_visualization

        visualizer = add_visualization(
            builder, scene, stack.fsm, stack.controller, scenario, meshcat, sensor=stack.sensor
        )

    diagram = builder.Build()
    diagram.set_name(f"slider_{controller_name.lower()}")
    return SliderDiagram(
        diagram=diagram,
        scenario=scenario,
        controller_name=controller_name,
        scene=scene,
        controller=stack.controller,
        fsm=stack.fsm,
        estimator=stack.estimator,
        stack=stack,
        loggers=loggers,
        visualizer=visualizer,
        meshcat=meshcat,
    )


def build_cpp_reference_diagram(scenario: Scenario, *, log_period_s: float | None = None):
    """The same diagram with only the three msea systems replaced by C++.

    Scene (plant, obstacle paths, x_V(t)), range sensor with its random
    sources and the same number of loggers at the same rates as
    ``build_slider_diagram``; the PerceptionEstimator, StageFsm and
    TankImpedanceController are replaced by Drake's C++ ``PidController``
    (kp = k_0, kd = b_0 on the desired state [x_V, 0]: exactly the IC law of
    eq. (4)) and constant sources standing in for their logged outputs. The
    speed baseline of ``benchmarks/paper_speed.py``.

    Returns:
        (diagram, scene).
    """
    from pydrake.systems.controllers import PidController
    from pydrake.systems.primitives import Multiplexer

    period_s = scenario.robot.control_period_s
    log_period_s = period_s if log_period_s is None else log_period_s
    sensor_period_s = scenario.estimator.sample_period_s
    builder = DiagramBuilder()
    scene = add_slider_scene(builder, scene_config(scenario))
    sensor = add_scenario_range_sensor(builder, scene, scenario.stack_config())
    desired = builder.AddNamedSystem("desired_state", Multiplexer([1, 1]))
    zero_velocity = builder.AddNamedSystem("zero_velocity", ConstantVectorSource([0.0]))
    builder.Connect(scene.reference_output_port, desired.get_input_port(0))
    builder.Connect(zero_velocity.get_output_port(), desired.get_input_port(1))
    pid = builder.AddNamedSystem(
        "cpp_pid",
        PidController(
            kp=[scenario.ic.stiffness_N_per_m], ki=[0.0], kd=[scenario.ic.damping_N_s_per_m]
        ),
    )
    builder.Connect(scene.robot_state_output_port, pid.get_input_port_estimated_state())
    builder.Connect(desired.get_output_port(), pid.get_input_port_desired_state())
    builder.Connect(pid.get_output_port_control(), scene.robot_actuation_input_port)

    def constant(name, size):
        return builder.AddNamedSystem(name, ConstantVectorSource([0.0] * size)).get_output_port()

    _add_loggers(
        builder,
        scene,
        {
            "range": (sensor.GetOutputPort("range_m"), sensor_period_s),
            "telemetry": (constant("telemetry_stand_in", len(TELEMETRY_FIELDS)), log_period_s),
            "decision": (constant("decision_stand_in", len(DECISION_FIELDS)), log_period_s),
            "estimate": (
                constant("estimate_stand_in", len(ESTIMATE_FIELDS) * sensor.num_obstacles),
                sensor_period_s,
            ),
        },
        log_period_s,
    )
    diagram = builder.Build()
    return diagram, scene


def simulate(
    built: SliderDiagram,
    *,
    seed: int | None = None,
    duration_s: float | None = None,
    record: bool = False,
    realtime_rate: float = 0.0,
) -> RunLog:
    """Runs a built diagram from its initial state and returns the logs.

    Args:
        built: from ``build_slider_diagram``.
        seed: sensor-noise seed (default: the scenario's).
        duration_s: simulated time (default: the scenario's).
        record: record a Meshcat animation (needs a Meshcat).
        realtime_rate: Simulator target realtime rate (0: as fast as possible).

    Returns:
        The logs.
    """
    scenario = built.scenario
    seed = scenario.seed if seed is None else seed
    duration_s = scenario.duration_s if duration_s is None else duration_s
    simulator = start_run(built, seed, record)
    context = simulator.get_mutable_context()
    simulator.set_target_realtime_rate(realtime_rate)
    start = time.perf_counter()
    simulator.AdvanceTo(duration_s)
    wall_time_s = time.perf_counter() - start
    finish_recording(built, record)
    return read_logs(built, context, wall_time_s)


def read_logs(built: SliderDiagram, context, wall_time_s: float) -> RunLog:
    """Copies the loggers' data out of a Context into a RunLog."""

    def data(name):
        log = built.loggers[name].FindLog(context)
        return log.sample_times().copy(), log.data().copy()

    time_s, robot = data("robot_state")
    _, obstacle = data("obstacle_state")
    _, force = data("interaction_force")
    _, reference = data("reference")
    sensor_time_s, range_m = data("range")
    _, telemetry = data("telemetry")
    telemetry = align_latched(telemetry, time_s)
    _, decision = data("decision")
    stage = decision[:1]
    metric = decision[_METRIC_OFFSET:]
    _, estimate = data("estimate")
    return RunLog(
        controller_name=built.controller_name,
        time_s=time_s,
        robot_position_m=robot[0],
        robot_velocity_m_per_s=robot[1],
        reference_position_m=reference[0],
        obstacle_position_m=obstacle[0],
        interaction_force_N=force[0],
        sensor_time_s=sensor_time_s,
        range_m=range_m[0],  # obstacle 0
        telemetry={name: telemetry[i] for i, name in enumerate(TELEMETRY_FIELDS)},
        metric={name: metric[i] for i, name in enumerate(METRIC_FIELDS)},
        # Obstacle 0's estimate (the slider's default single obstacle).
        estimate={name: estimate[i] for i, name in enumerate(ESTIMATE_FIELDS)},
        fsm_stage=stage[0],
        wall_time_s=wall_time_s,
        input_faults=input_fault_counts(built.stack, context),
    )
