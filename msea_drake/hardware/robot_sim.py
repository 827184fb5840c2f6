"""``msea-drake robot-sim``: the arm station as its own process, over LCM.

It plays the robot and its perception, as drake-franka-driver and a camera
process would: every control period T_R it publishes ``PANDA_STATUS`` (q, v
and the applied torque, through Drake's ``PandaStatusSender``) and
``MSEA_PERCEPTION`` (the station's sensor outputs and F_I,
``msea_drake.hardware.messages``), then steps the plant with the torque of
the newest ``PANDA_COMMAND``.

Commands are checked before they reach the plant (mode, size, finite, within
the effort limits); a refused one is counted and does not count as a
command. Without a valid command for longer than ``expire_s`` (0.1 s by
default, drake-franka-driver's ``--expire_sec``) the station brakes: the
joints are damped to rest with gravity compensated, then held where they
stopped (:func:`braking_torque`). A valid command ends the brake and the
arm resumes. Before the first command the station brakes too (it holds
the arm at home).

Real time (default): the station's time follows the wall clock, one step
per T_R, and the newest command at each step is applied (a command answers
the status of the step before: one period of latency, as on a real robot).
If a step takes longer than T_R the station runs slower than real time; the
summary reports the factor. A command is applied only while the status it
answers is at most ``max_command_age_s`` (5 ms) old in robot time: a torque
computed from a state that much older is open loop, and under load it made
the arm hit the person at 2.4 m/s (2600 N) when commands trailed by 9 ms.
Older, the station brakes, and counts the steps. Lockstep (``lockstep=True``): after each status
the station waits for the command that answers it (its ``utime``) and only
then steps, so a run is reproducible and matches the in-process arm run.

The summary (``DIR/summary.json``) has the arm command's per-controller
keys that the world alone can measure (peak and impulse of the force on the
person, contact intervals, the closing speed at contact, TCP tracking) under
``controllers.<name>`` (``remote`` unless given), the arm command's health
verdict from the world's logs (``health.<name>``: tracking over all ticks,
table and self contact, joint limits, finiteness), and the station's own
record under ``station`` (commands, refusals, brake time).
"""

import dataclasses
import json
import math
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, PassThrough

from msea_drake.hardware.brake import Brake
from msea_drake.hardware.messages import (
    COMMAND_CHANNEL,
    DEFAULT_EXPIRE_S,
    DEFAULT_MAX_COMMAND_AGE_S,
    PERCEPTION_CHANNEL,
    PerceptionCodec,
    add_status_publisher,
    decode_command,
    handle_all,
)
from msea_drake.metrics import CONTACT_FORCE_THRESHOLD_N
from msea_drake.scenes.arm.control_plant import make_arm_control_plant
from msea_drake.scenes.arm.health import run_health
from msea_drake.scenes.arm.scenario import ArmScenario
from msea_drake.scenes.arm.station import add_arm_station
from msea_drake.scenes.arm.station_ports import OUTPUT_NAMES
from msea_drake.systems.range_sensor import CLOSEST_PAIR_FIELDS, CLOSEST_PAIR_SIZE

_GAP = CLOSEST_PAIR_FIELDS.index("gap_m")


@dataclasses.dataclass
class _CommandInbox:
    """The newest valid command and the refusals (filled by the LCM callback)."""

    num_joints: int
    limits: np.ndarray
    torque: np.ndarray | None = None
    utime: int | None = None
    received_wall_s: float = -math.inf
    received: int = 0
    refused: dict = dataclasses.field(default_factory=dict)

    def handle(self, data: bytes) -> None:
        utime, torque, reason = decode_command(data, self.num_joints, self.limits)
        if reason is not None:
            self.refused[reason] = self.refused.get(reason, 0) + 1
            return
        self.received += 1
        self.torque, self.utime, self.received_wall_s = torque, utime, time.perf_counter()


def _world(scenario: ArmScenario, lcm):
    """The station with its torque input, status publisher and loggers."""
    period_s = scenario.robot.control_period_s
    builder = DiagramBuilder()
    station = add_arm_station(builder, scenario)
    ports = station.ports
    joints = ports.joint_torque.size()
    torque = builder.AddNamedSystem("joint_torque_in", PassThrough(joints))
    builder.ExportInput(torque.get_input_port(), "joint_torque")
    builder.Connect(torque.get_output_port(), ports.joint_torque)
    arm = station.arm
    publisher = add_status_publisher(
        builder,
        lcm,
        joints,
        ports.robot_state,
        torque.get_output_port(),
        arm.plant.get_generalized_contact_forces_output_port(arm.robot_model),
    )
    for name in OUTPUT_NAMES:
        builder.ExportOutput(getattr(ports, name), name)
    if ports.bubble_shape is not None:
        builder.ExportOutput(ports.bubble_shape, "bubble_shape")
    loggers = {
        "state": LogVectorOutput(ports.robot_state, builder, period_s),
        "forces": LogVectorOutput(station.human_contact_forces_output_port, builder, period_s),
        "pairs": LogVectorOutput(ports.closest_pairs, builder, period_s),
        # Every model's state: the health verdict re-poses the scene with it.
        "plant": LogVectorOutput(station.arm.plant.get_state_output_port(), builder, period_s),
    }
    diagram = builder.Build()
    return diagram, station, publisher, loggers


def world_metrics(scenario: ArmScenario, control, time_s, state, forces, pairs) -> dict:
    """The arm summary's keys that the world alone measures (module doc).

    Args:
        scenario: the scenario (its reference is the nominal path).
        control: the robot's ``ArmControlPlant`` (forward kinematics).
        time_s: tick times (T,).
        state: [q, v] per tick (2 n, T).
        forces: contact force on each part (3 N, T).
        pairs: the sensor's closest pairs (N rows, T).

    Returns:
        ``peak_interaction_force_N``, ``contact_impulse_Ns``,
        ``contact_intervals_s``, ``closing_speed_at_contact_m_per_s`` (the
        fastest contact's -d(gap)/dt over the two ticks before it),
        ``tracking_rmse_m`` (TCP against the nominal reference) and
        ``all_finite``.
    """
    period_s = float(time_s[1] - time_s[0]) if time_s.size > 1 else 0.0
    count = forces.shape[0] // 3
    per_part = np.linalg.norm(forces.reshape(count, 3, -1), axis=1)
    # |sum of the forces on the person|, as the arm command's summary counts it.
    force = np.linalg.norm(forces.reshape(count, 3, -1).sum(axis=0), axis=0)
    contact = force > CONTACT_FORCE_THRESHOLD_N
    edges = np.flatnonzero(np.diff(np.concatenate(([0], contact.astype(int), [0]))))
    gaps = pairs.reshape(count, CLOSEST_PAIR_SIZE, -1)[:, _GAP, :]
    intervals, speeds = [], []
    for start, end in zip(edges[::2], edges[1::2], strict=True):
        intervals.append([float(time_s[start]), float(time_s[end - 1])])
        part = int(np.argmax(per_part[:, start]))
        before = max(start - 2, 0)
        if start > before and period_s > 0.0:
            speeds.append(
                float((gaps[part, before] - gaps[part, start]) / ((start - before) * period_s))
            )
    plant = control.plant
    context = plant.CreateDefaultContext()
    n = plant.num_positions()
    errors = []
    for k in range(time_s.size):
        plant.SetPositions(context, state[:n, k])
        tcp = control.tcp_frame.CalcPoseInWorld(context).translation()
        errors.append(np.linalg.norm(scenario.reference.position_m(float(time_s[k])) - tcp))
    errors = np.asarray(errors)
    return {
        "peak_interaction_force_N": float(force.max()) if force.size else 0.0,
        "contact_impulse_Ns": float(force.sum() * period_s),
        "contact_intervals_s": intervals,
        "closing_speed_at_contact_m_per_s": max(speeds) if speeds else None,
        "tracking_rmse_m": float(np.sqrt(np.mean(errors**2))) if errors.size else None,
        "all_finite": bool(np.isfinite(state).all() and np.isfinite(forces).all()),
    }


def run_robot_sim(
    scenario: ArmScenario,
    *,
    lcm_url: str,
    duration_s: float,
    out_dir: Path,
    lockstep: bool = False,
    expire_s: float = DEFAULT_EXPIRE_S,
    max_command_age_s: float = DEFAULT_MAX_COMMAND_AGE_S,
    name: str = "remote",
    first_command_timeout_s: float = 30.0,
    lockstep_timeout_s: float = 5.0,
    on_ready=None,
) -> dict:
    """Runs the station over LCM for ``duration_s`` and writes ``summary.json``.

    Args:
        scenario: the arm scenario (world, sensor, robot).
        lcm_url: the DrakeLcm URL (keep ``?ttl=0`` off a robot network).
        duration_s: simulated time (s).
        out_dir: where ``summary.json`` goes.
        lockstep: wait for each status's command before stepping.
        expire_s: command age (wall s) beyond which the station brakes.
        max_command_age_s: real time only: a command that answers a status
            older than this (robot s) is not applied; the station brakes
            (module doc).
        name: the controller's name in the summary.
        first_command_timeout_s: lockstep only: how long (wall s) to wait
            for a controller to answer the first status.
        lockstep_timeout_s: lockstep only: how long (wall s) a later status
            waits for its answer before the controller is taken as gone (the
            station then brakes and steps on without waiting). Lockstep has
            no real time, so this is not ``expire_s``: a loaded host may
            delay an answer by far more than 0.1 s.
        on_ready: None, or called once the station is built and listening.

    Returns:
        The summary.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    period_s = scenario.robot.control_period_s
    lcm = DrakeLcm(lcm_url)
    diagram, station, publisher, loggers = _world(scenario, lcm)
    control = make_arm_control_plant(scenario.robot)
    brake = Brake(control)
    joints = control.info.num_joints
    inbox = _CommandInbox(joints, np.asarray(control.torque_limits_N_m, dtype=float))
    lcm.Subscribe(COMMAND_CHANNEL, inbox.handle)
    ports = station.ports
    codec = PerceptionCodec(
        tuple(obstacle.name for obstacle in station.arm.obstacles), ports.bubble_shape is not None
    )
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(int(scenario.seed)))
    station.set_initial_state(context)
    simulator.Initialize()
    publisher_context = publisher.GetMyContextFromRoot(context)
    torque_port = diagram.GetInputPort("joint_torque")
    outputs = {name: diagram.GetOutputPort(name) for name in OUTPUT_NAMES}
    bubble_port = diagram.GetOutputPort("bubble_shape") if ports.bubble_shape is not None else None
    steps = round(duration_s / period_s)
    braked_steps = brake_episodes = overruns = too_old = 0
    max_age_us = round(max_command_age_s * 1e6)
    brake_intervals = []
    hold_after = []  # per brake interval: s until the arm was at rest and held
    braking = silent = False
    if on_ready is not None:
        on_ready()
    # Before the first step: the brake's torque (the arm held at home).
    torque_port.FixValue(context, brake.torque(outputs["robot_state"].Eval(context).copy()))
    start_wall = time.perf_counter()
    for step in range(steps):
        # The status's stamp as Drake's sender writes it (int(t * 1e6)).
        utime = int(context.get_time() * 1e6)
        state = outputs["robot_state"].Eval(context).copy()
        # Perception, then status, of time t (with the torque of the step
        # before): a controller that answers the status has the perception.
        perception = codec.encode(
            utime,
            outputs["range_m"].Eval(context),
            outputs["range_valid"].Eval(context),
            outputs["closest_pairs"].Eval(context),
            bubble_port.Eval(context) if bubble_port is not None else None,
            outputs["interaction_force_N"].Eval(context),
        ).encode()

        def publish(perception=perception):
            lcm.Publish(PERCEPTION_CHANNEL, perception)
            publisher.ForcedPublish(publisher_context)

        publish()
        if lockstep:
            fresh, silent = _lockstep_wait(
                lcm, inbox, utime, publish, silent, lockstep_timeout_s, first_command_timeout_s
            )
        else:
            # Until the step's wall-clock deadline, and at least once (a
            # station behind real time still reads its commands).
            deadline = start_wall + (step + 1) * period_s
            handle_all(lcm, 0)
            if time.perf_counter() > deadline:
                overruns += 1  # this step's work did not fit in its period
            while (remaining_ms := (deadline - time.perf_counter()) * 1e3) > 0.0:
                handle_all(lcm, max(0, min(int(remaining_ms), 1)))
            fresh = time.perf_counter() - inbox.received_wall_s <= expire_s
            # A command answers the status of its utime: applied to a state
            # that much older, a torque law is open loop (measured under
            # load: commands 9 ms behind made the arm hit the person at
            # 2.4 m/s and 2600 N). Older than max_command_age_s: brake.
            if fresh and inbox.utime is not None and utime - inbox.utime > max_age_us:
                fresh = False
                too_old += 1
        if fresh and inbox.torque is not None:
            brake.release()
            torque = inbox.torque
            braking = False
        else:
            torque = brake.torque(state)
            braked_steps += 1
            if not braking:
                brake_episodes += 1
                brake_intervals.append([step * period_s, step * period_s])
                hold_after.append(None)
            brake_intervals[-1][1] = (step + 1) * period_s
            if brake.holding and hold_after[-1] is None:
                hold_after[-1] = (step + 1) * period_s - brake_intervals[-1][0]
            braking = True
        torque_port.FixValue(context, torque)
        simulator.AdvanceTo((step + 1) * period_s)
    wall_s = time.perf_counter() - start_wall
    final_state = outputs["robot_state"].Eval(context).copy()
    data = {key: logger.FindLog(context) for key, logger in loggers.items()}
    metrics = world_metrics(
        scenario,
        control,
        data["state"].sample_times(),
        data["state"].data(),
        data["forces"].data(),
        data["pairs"].data(),
    )
    metrics["wall_time_s"] = wall_s
    verdict = run_health(
        SimpleNamespace(
            scene=SimpleNamespace(arm=station.arm, control=control),
            diagram=diagram,
            scenario=scenario,
        ),
        SimpleNamespace(
            plant_state=data["plant"].data(),
            robot_position_rad=data["state"].data()[:joints],
            time_s=data["state"].sample_times(),
        ),
        metrics,
    )
    summary = {
        "scenario": scenario.name,
        "seed": int(scenario.seed),
        "duration_s": float(duration_s),
        "lockstep": bool(lockstep),
        "controllers": {name: metrics},
        "claims": {},
        # The arm job's verdict (scenes/arm/health.py), from the world's logs.
        "health": {name: verdict},
        "station": {
            "commands_received": inbox.received,
            "commands_refused": dict(inbox.refused),
            "braked_s": braked_steps * period_s,
            "brake_episodes": brake_episodes,
            "brake_intervals_s": brake_intervals,
            "brake_hold_after_s": hold_after,
            "expire_s": expire_s,
            "max_command_age_s": max_command_age_s,
            "steps_braked_for_old_commands": too_old,
            "realtime_factor": (steps * period_s) / wall_s if wall_s > 0.0 else None,
            "late_steps": overruns,
            "final_state_finite": bool(np.isfinite(final_state).all()),
            "final_speed_rad_per_s": float(np.max(np.abs(final_state[joints:]))),
        },
    }
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


#: Lockstep: until the first command, the status is sent again this often (s)
#: (a controller that subscribes later must see one).
_HANDSHAKE_REPEAT_S = 0.02
#: Lockstep: an unanswered status is sent again this often (s).
_REPEAT_S = 0.05


def _answers(command_utime: int | None, utime: int) -> bool:
    """Whether a command's utime answers the status of ``utime`` (us)."""
    return command_utime is not None and command_utime == utime


def _lockstep_wait(lcm, inbox, utime, publish, silent, timeout_s, first_timeout_s):
    """Waits for the command answering ``utime``; returns (answered, silent).

    Before the first command the status is repeated until a controller
    answers, for at most ``first_timeout_s``. Afterwards a status waits
    ``timeout_s``; one that went unanswered makes the station silent: it steps
    on, braking, without waiting, until a command arrives again (a controller
    that comes back), then waits again.
    """
    if inbox.received == 0:
        # Handshake: a controller that subscribes later must see a status.
        return _wait_answer(lcm, inbox, utime, publish, first_timeout_s, _HANDSHAKE_REPEAT_S)
    received = inbox.received
    handle_all(lcm, 0)
    if silent and inbox.received == received:
        return _answers(inbox.utime, utime), True
    # A status or its answer may have been dropped (UDP): the status is sent
    # again; the controller answers a repeat with the same command.
    return _wait_answer(lcm, inbox, utime, publish, timeout_s, _REPEAT_S)


def _wait_answer(lcm, inbox, utime, publish, timeout_s, repeat_s):
    """Waits up to ``timeout_s`` for the answer, sending the status every ``repeat_s``."""
    now = time.perf_counter()
    deadline = now + timeout_s
    repeat = now + repeat_s
    while not _answers(inbox.utime, utime) and time.perf_counter() < deadline:
        handle_all(lcm, 1)
        if time.perf_counter() >= repeat:
            publish()
            repeat += repeat_s
    answered = _answers(inbox.utime, utime)
    return answered, not answered
