"""The arm's run log and simulation: :class:`ArmRunLog`, :func:`simulate_arm`.

:func:`simulate_arm` runs a built arm diagram (``msea_drake.scenes.arm.diagram``)
and :func:`read_arm_logs` reads its loggers into an :class:`ArmRunLog`, one
column per control tick. Moved from ``msea_drake.scenes.arm.diagram``, which
re-exports them.
"""

import dataclasses
import time

import numpy as np

from msea_drake.diagrams.msea_stack import input_fault_counts
from msea_drake.diagrams.run import align_latched, finish_recording, limit_wall_time, start_run
from msea_drake.scenes.arm.handles import ArmDiagram
from msea_drake.systems.arm_task_controller import TASK_TELEMETRY_FIELDS
from msea_drake.systems.controller import TELEMETRY_FIELDS
from msea_drake.systems.stage_fsm import METRIC_FIELDS
from msea_drake.systems.time_scaled_reference import TIME_SCALING_FIELDS


@dataclasses.dataclass
class ArmRunLog:
    """Logged signals of one arm run, one column per control tick.

    Attributes:
        controller_name: one of ``ARM_CONTROLLER_NAMES`` (the controller
            table, ``msea_drake.controllers.registry``).
        time_s: tick times (s).
        robot_position_rad: q (n, T).
        task: ``TASK_TELEMETRY_FIELDS`` -> (T,), along the critical axis of
            each tick.
        telemetry: the stack controller's ``TELEMETRY_FIELDS`` -> (T,),
            re-timed onto the tick that computed them.
        metric: the critical obstacle's ``METRIC_FIELDS`` -> (T,).
        stage: the FSM's stage (T,).
        human_forces_N: contact force on each obstacle (N, 3, T), world.
        obstacle_positions_m: each obstacle's centre (N, 3, T).
        obstacle_velocities_m_per_s: each obstacle's velocity (N, 3, T).
        plant_state: the whole plant's state (every model) (T columns).
        contact_axes: every obstacle's ``AXIS_FIELDS`` row (N, 5, T).
        axes: every obstacle's u (N, 3, T).
        fault_latched: the ArmTaskController's fault flag at the end of the
            run: a non-finite input made it command its safe action.
        input_faults: the stack's counts of measurements and inputs out of
            range (``msea_drake.diagrams.msea_stack.input_fault_counts``).
        obstacle_names: the obstacles' names.
        wall_time_s: the simulation's wall time (s).
        ticks: controller ticks computed in the run.
        steps: plant steps in the run.
        nominal_reference_m: p_ref(t) of the scenario's reference (3, T),
            the path every controller is judged against (SSM tracks it
            time-scaled, ``task``'s reference_* is the scaled one).
        time_scaling: SSM's ``TIME_SCALING_FIELDS`` -> (T,) (sigma, r,
            v_allowed, v_h), re-timed onto the tick that computed them;
            None for the other controllers.
    """

    controller_name: str
    time_s: np.ndarray
    robot_position_rad: np.ndarray
    task: dict
    telemetry: dict
    metric: dict
    stage: np.ndarray
    human_forces_N: np.ndarray
    obstacle_positions_m: np.ndarray
    obstacle_velocities_m_per_s: np.ndarray
    plant_state: np.ndarray
    contact_axes: np.ndarray
    axes: np.ndarray
    fault_latched: bool
    obstacle_names: tuple
    wall_time_s: float
    ticks: int
    steps: int
    nominal_reference_m: np.ndarray | None = None
    time_scaling: dict | None = None
    input_faults: dict = dataclasses.field(default_factory=dict)

    @property
    def tcp_error_m(self) -> np.ndarray:
        """|p_ref(t) - p_TCP| (T,) (m), against the nominal reference.

        For SSM the reference it tracks is time-scaled; the time it loses
        counts as tracking error. Without ``nominal_reference_m``: the
        reference the task controller was given.
        """
        tcp = np.array([self.task[f"tcp_{axis}_m"] for axis in "xyz"])
        reference = self.nominal_reference_m
        if reference is None:
            reference = np.array([self.task[f"reference_{axis}_m"] for axis in "xyz"])
        return np.linalg.norm(reference - tcp, axis=0)

    @property
    def contact_force_N(self) -> np.ndarray:
        """|sum of the contact forces on the human| (T,) (N)."""
        return np.linalg.norm(self.human_forces_N.sum(axis=0), axis=0)


def simulate_arm(
    built: ArmDiagram,
    *,
    seed: int | None = None,
    duration_s: float | None = None,
    record: bool = False,
    probe=None,
    probe_window_s: tuple[float, float] = (0.0, 0.0),
    wall_time_limit_s: float | None = None,
) -> ArmRunLog:
    """Runs a built arm diagram from its initial state.

    Args:
        built: from :func:`build_arm_diagram`.
        seed: sensor seed (default: the scenario's).
        duration_s: simulated time (default: the scenario's).
        record: record a Meshcat animation (needs a Meshcat).
        probe: optional ``probe(root_context)``, called after every plant
            step within ``probe_window_s`` (for checks that need the
            Context, e.g. the ContactResults).
        probe_window_s: (start, end) times (s) of the probe.
        wall_time_limit_s: stop the run with a RuntimeError naming the limit
            once its wall time passes this (s); None: no limit
            (``msea_drake.diagrams.run.limit_wall_time``).

    Returns:
        The logs.
    """
    scenario = built.scenario
    seed = scenario.seed if seed is None else seed
    duration_s = scenario.duration_s if duration_s is None else duration_s
    simulator = start_run(built, seed, record)
    limit_wall_time(simulator, wall_time_limit_s)
    context = simulator.get_mutable_context()
    controller = built.stack.controller
    ticks_before = controller.num_ticks_computed
    start = time.perf_counter()
    if probe is not None:
        period_s = scenario.robot.control_period_s
        first, last = probe_window_s
        simulator.AdvanceTo(first)
        step = round(first / period_s)
        while (step + 1) * period_s <= min(last, duration_s) + 1e-12:
            step += 1
            simulator.AdvanceTo(step * period_s)
            probe(context)
    simulator.AdvanceTo(duration_s)
    wall_time_s = time.perf_counter() - start
    finish_recording(built, record)
    ticks = controller.num_ticks_computed - ticks_before
    steps = round(duration_s / scenario.robot.control_period_s)
    return read_arm_logs(built, context, wall_time_s, ticks, steps)


def read_arm_logs(built: ArmDiagram, context, wall_time_s: float, ticks: int, steps: int):
    """Copies the loggers' data out of a Context into an ArmRunLog."""

    def data(name):
        log = built.loggers[name].FindLog(context)
        return log.sample_times().copy(), log.data().copy()

    time_s, robot = data("robot_state")
    _, task = data("task")
    _, telemetry = data("telemetry")
    telemetry = align_latched(telemetry, time_s)
    _, decision = data("decision")
    decision = align_latched(decision)
    _, forces = data("human_forces")
    forces = align_latched(forces)
    count = len(built.scene.obstacles)
    obstacle_states = np.array([data(f"obstacle_{i}")[1] for i in range(count)])
    _, plant_state = data("plant_state")
    _, axes_rows = data("contact_axes")
    _, axis_state = data("axis_state")
    time_scaling = None
    if "time_scaling" in built.loggers:
        _, scaling = data("time_scaling")
        scaling = align_latched(scaling)
        time_scaling = {name: scaling[i] for i, name in enumerate(TIME_SCALING_FIELDS)}
    reference = built.scenario.reference
    angle = (
        np.multiply.outer(reference.angular_frequency_rad_per_s, time_s)
        + np.asarray(reference.phase_rad)[:, np.newaxis]
    )
    nominal = np.asarray(reference.center_m)[:, np.newaxis] + np.asarray(reference.amplitude_m)[
        :, np.newaxis
    ] * np.sin(angle)
    return ArmRunLog(
        controller_name=built.controller_name,
        time_s=time_s,
        robot_position_rad=robot[: built.scene.control.info.num_joints],
        task={name: task[i] for i, name in enumerate(TASK_TELEMETRY_FIELDS)},
        telemetry={name: telemetry[i] for i, name in enumerate(TELEMETRY_FIELDS)},
        metric={name: decision[2 + i] for i, name in enumerate(METRIC_FIELDS)},
        stage=decision[0],
        human_forces_N=forces.reshape(count, 3, -1),
        obstacle_positions_m=obstacle_states[:, :3],
        obstacle_velocities_m_per_s=obstacle_states[:, 3:],
        plant_state=plant_state,
        contact_axes=axes_rows.reshape(count, 5, -1),
        axes=axis_state[count:].reshape(count, 3, -1),
        fault_latched=built.scene.task.fault_latched(context),
        input_faults=input_fault_counts(built.stack, context),
        obstacle_names=tuple(obstacle.name for obstacle in built.scene.obstacles),
        wall_time_s=wall_time_s,
        ticks=ticks,
        steps=steps,
        nominal_reference_m=nominal,
        time_scaling=time_scaling,
    )
