"""``msea-drake control``: the arm's controller as its own process, over LCM.

It subscribes to ``PANDA_STATUS`` and ``MSEA_PERCEPTION`` and answers every
status with one ``PANDA_COMMAND`` (torque mode, through Drake's
``PandaCommandSender``), computed by the controller Diagram of
``msea_drake.scenes.arm.controller_diagram`` for any controller of the table.
That Diagram knows the world only through the station's port contract and
the scenario (``msea_drake.scenes.arm.contract``): it works the same against
``msea-drake robot-sim``, or a real Panda behind drake-franka-driver with a
perception process publishing ``MSEA_PERCEPTION``.

The loop, per status of time t: decode and check it (``messages``), fix the
Diagram's inputs with it and the newest perception, read the joint torque,
publish it with the status's ``utime``, and advance the Diagram to t + T_R
(its discrete updates at t). Statuses that the loop missed (a late tick)
are stepped over with the inputs held, and counted.

Faults degrade to the safe action, never to an exception:

- a refused status (garbage, another ``num_joints``, NaN, an old or repeated
  ``utime``) is dropped and counted; that tick is answered with the safe
  action, the brake of ``msea_drake.hardware.brake`` at the last valid
  state;
- status loss: while no valid status arrives for ``status_timeout_s``
  (0.05 s) the
  loop commands the brake from the last valid state, its velocity term
  fading as the arm would stop (v e^(-t/tau)), so no torque is held forever;
  the lost periods are counted;
- perception older than ``2 T_s`` (or none yet): every range reading is
  marked missing, so the estimator holds or drops its estimate and the FSM
  falls to its conservative stages (``msea_drake.core.metric``); counted;
- robot-sim gone (no status for ``idle_exit_s``), or the wall-clock limit:
  the loop ends, writes ``loop.json`` and exits 0.

``loop.json``: ``rate_hz``, ``ticks`` (statuses answered by the
controller), ``deadline_misses`` (ticks whose command left more than T_R
after its status arrived, plus statuses stepped over), ``tick_time_s``
(the Diagram's compute time per tick: p50, p99, max), ``status_age_s``
(from a status's arrival to its command's publication: p50, p99, max) and
``faults``.
"""

import json
import math
import time
from pathlib import Path

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import PassThrough

from msea_drake.hardware.brake import BRAKE_TIME_CONSTANT_S, Brake
from msea_drake.hardware.messages import (
    PERCEPTION_CHANNEL,
    STATUS_CHANNEL,
    PerceptionCodec,
    add_command_publisher,
    decode_status,
    handle_all,
)
from msea_drake.scenes.arm.contract import station_contract
from msea_drake.scenes.arm.control_plant import make_arm_control_plant
from msea_drake.scenes.arm.controller_diagram import build_arm_controller_diagram
from msea_drake.scenes.arm.scenario import ArmScenario
from msea_drake.scenes.arm.station_ports import OUTPUT_NAMES

#: A status more than this (s) ahead of the Diagram's time is a jump: it is
#: not stepped through (a hostile or restarted clock must not make the loop
#: compute for hours).
MAX_STEP_OVER_S = 1.0


class _Inbox:
    """The newest valid status and perception, and the refusals (LCM callbacks)."""

    def __init__(self, num_joints: int, codec: PerceptionCodec):
        self.num_joints = num_joints
        self.codec = codec
        self.status = None  # (utime, [q, v], arrival wall s)
        self.new_status = False
        self.perception = None  # (utime, ports)
        self.refused = {}
        self.repeated = 0
        self.repeat_pending = False
        self.refused_since_tick = False  # a status refused since the last answer

    def _refuse(self, reason: str) -> None:
        self.refused[reason] = self.refused.get(reason, 0) + 1

    def on_status(self, data: bytes) -> None:
        last = self.status[0] if self.status is not None else None
        utime, state, reason = decode_status(data, self.num_joints, last)
        if reason == "status repeated":
            # The robot sent it again (it waits for an answer that was lost):
            # answered again with the same command, not a fault.
            self.repeated += 1
            self.repeat_pending = True
            return
        if reason is not None:
            self._refuse(reason)
            self.refused_since_tick = True
            return
        self.status = (utime, state, time.perf_counter())
        self.new_status = True

    def on_perception(self, data: bytes) -> None:
        ports, reason = self.codec.decode(data)
        if reason is not None:
            self._refuse(reason)
            return
        self.perception = (ports.pop("timestamp"), ports)


def _quantiles(values) -> dict:
    """p50, p99 and max of a list (None when empty)."""
    if not values:
        return {"p50": None, "p99": None, "max": None}
    array = np.asarray(values)
    return {
        "p50": float(np.quantile(array, 0.5)),
        "p99": float(np.quantile(array, 0.99)),
        "max": float(array.max()),
    }


def run_control(
    scenario: ArmScenario,
    controller_name: str,
    *,
    lcm_url: str,
    duration_s: float,
    out_dir: Path,
    status_timeout_s: float | None = None,
    idle_exit_s: float = 2.0,
    max_wall_s: float | None = None,
    on_ready=None,
) -> dict:
    """Runs the controller over LCM until the statuses reach ``duration_s``.

    Args:
        scenario: the arm scenario (the controller's parameters, the robot
            model, the station's contract).
        controller_name: a row of the controller table.
        lcm_url: the DrakeLcm URL.
        duration_s: the robot time (s) of the last status to answer.
        out_dir: where ``loop.json`` goes.
        status_timeout_s: no valid status for this long (wall s) is status
            loss (default 0.05 s: half the robot's own command expiry, so the
            controller brakes first; a simulated robot may step slower than
            real time, lockstep above all).
        idle_exit_s: no status at all for this long (wall s), after the
            first, ends the loop (the robot side is gone).
        max_wall_s: ends the loop after this many wall seconds (default
            10 duration + 30).
        on_ready: None, or called once the controller is built and listening.

    Returns:
        The loop record (``loop.json``).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    period_s = scenario.robot.control_period_s
    status_timeout_s = 0.05 if status_timeout_s is None else status_timeout_s
    max_wall_s = 10.0 * duration_s + 30.0 if max_wall_s is None else max_wall_s
    contract = station_contract(scenario)
    built = build_arm_controller_diagram(
        scenario,
        controller_name,
        robot_geometries=contract.robot_geometries,
        body_regions=contract.body_regions,
        bubble_shape=contract.bubble_shape,
    )
    controller = built.diagram
    joints, count = built.num_joints, built.num_obstacles
    lcm = DrakeLcm(lcm_url)
    codec = PerceptionCodec(contract.obstacle_names, contract.bubble_shape)
    inbox = _Inbox(joints, codec)
    lcm.Subscribe(STATUS_CHANNEL, inbox.on_status)
    lcm.Subscribe(PERCEPTION_CHANNEL, inbox.on_perception)
    # Drake's command sender and publisher, fed by the torque this loop chose.
    builder = DiagramBuilder()
    torque_in = builder.AddNamedSystem("command_torque", PassThrough(joints))
    builder.ExportInput(torque_in.get_input_port(), "torque")
    publisher = add_command_publisher(builder, lcm, joints, torque_in.get_output_port())
    command = builder.Build()
    command_context = command.CreateDefaultContext()
    publisher_context = publisher.GetMyContextFromRoot(command_context)
    command_torque = command.get_input_port(0)

    def publish(utime: int, torque) -> None:
        # Drake's sender stamps int(t * 1e6): half a microsecond more makes
        # that the status's utime exactly.
        command_context.SetTime((utime + 0.5) * 1e-6)
        command_torque.FixValue(command_context, torque)
        publisher.ForcedPublish(publisher_context)

    simulator = Simulator(controller)
    context = simulator.get_mutable_context()
    controller.SetRandomContext(context, RandomGenerator(int(scenario.seed)))
    simulator.Initialize()
    inputs = {name: controller.GetInputPort(name) for name in OUTPUT_NAMES}
    bubble_port = controller.GetInputPort("bubble_shape") if contract.bubble_shape else None
    torque_port = controller.GetOutputPort("joint_torque")
    fault_port = controller.GetOutputPort("fault")
    brake = Brake(make_arm_control_plant(scenario.robot))
    stale_after_s = max(2.0 * scenario.estimator.sample_period_s, 3.0 * period_s)
    no_reading = np.zeros(count)
    # Until the first messages: no reading, no force, the robot at rest at
    # the scenario's home (the Diagram must have inputs to advance).
    from msea_drake.systems.range_sensor import CLOSEST_PAIR_SIZE

    rest = np.concatenate((built.scene.task_home_rad, np.zeros(joints)))
    inputs["robot_state"].FixValue(context, rest)
    inputs["range_m"].FixValue(context, np.full(count, np.inf))
    inputs["range_valid"].FixValue(context, no_reading)
    inputs["closest_pairs"].FixValue(context, np.zeros(CLOSEST_PAIR_SIZE * count))
    inputs["interaction_force_N"].FixValue(context, np.zeros(3))
    if bubble_port is not None:
        bubble_port.FixValue(context, np.full(2 * count, np.nan))

    # The robot's last status is that of t = duration - T_R.
    last_tick = round(duration_s / period_s) - 1
    if on_ready is not None:
        on_ready()
    ticks = misses = skipped = lost = lost_in_episode = stale = safe = 0
    tick_times, ages = [], []
    last_valid = None  # (utime, state, wall s)
    last_command = None  # (utime, torque) of the last answer
    origin_utime = None
    jumps = 0
    controller_fault = False
    start = time.perf_counter()
    last_arrival = None
    done = False
    while not done:
        now = time.perf_counter()
        if now - start > max_wall_s:
            break
        if last_arrival is not None and now - last_arrival > idle_exit_s:
            break
        handle_all(lcm, 1)
        if inbox.repeat_pending:
            inbox.repeat_pending = False
            if last_command is not None:
                publish(*last_command)
        if inbox.refused_since_tick and last_valid is not None:
            # A refused status: answered with the safe action (module doc).
            inbox.refused_since_tick = False
            publish(last_valid[0], brake.torque(last_valid[1]))
            safe += 1
        if not inbox.new_status:
            if last_valid is not None and time.perf_counter() - last_valid[2] > status_timeout_s:
                # Status loss: the brake from the last valid state, its
                # velocity term fading as the arm would stop.
                silent_s = time.perf_counter() - last_valid[2]
                state = last_valid[1].copy()
                state[joints:] *= math.exp(-silent_s / BRAKE_TIME_CONSTANT_S)
                lost_now = int((silent_s - status_timeout_s) / period_s)
                if lost_now > lost_in_episode:
                    lost += lost_now - lost_in_episode
                    lost_in_episode = lost_now
                    # Stamped with the time the robot has reached by now, not
                    # the old status's: it answers no status (a lockstep
                    # robot waits for the real answer, a real-time one
                    # applies the newest command).
                    publish(last_valid[0] + round(silent_s * 1e6), brake.torque(state))
                    safe += 1
            continue
        inbox.new_status = False
        lost_in_episode = 0
        utime, state, arrival = inbox.status
        last_arrival = arrival
        last_valid = (utime, state, arrival)
        if origin_utime is None:
            # The robot's clock starts where it likes (robot-sim at 0,
            # drake-franka-driver at the wall clock's microseconds since the
            # epoch): the Diagram's time counts from the first status.
            origin_utime = utime
        # The robot's time on the control grid: a status stamp is whole
        # microseconds (Drake's sender truncates t * 1e6: 0.008 s -> 7999).
        now_s = round((utime - origin_utime) * 1e-6 / period_s) * period_s
        if now_s + 1e-9 < context.get_time():
            continue  # not after the Diagram's time: cannot be answered
        if now_s > context.get_time() + MAX_STEP_OVER_S:
            # A jump (a restarted robot, a clock step): the Diagram does not
            # step through it; the status is taken as the next tick.
            jumps += 1
            origin_utime = utime - round((context.get_time()) * 1e6)
            now_s = context.get_time()
        if now_s > context.get_time() + 0.5 * period_s:
            # Statuses the loop missed: step over them with the inputs held.
            skipped += round((now_s - context.get_time()) / period_s)
            simulator.AdvanceTo(now_s)
        compute_start = time.perf_counter()
        inputs["robot_state"].FixValue(context, state)
        perception = inbox.perception
        # Both stamps are the robot side's clock.
        fresh = perception is not None and (utime - perception[0]) * 1e-6 <= stale_after_s
        if perception is not None:
            ports = perception[1]
            inputs["closest_pairs"].FixValue(context, ports["closest_pairs"])
            inputs["range_m"].FixValue(context, ports["range_m"])
            inputs["interaction_force_N"].FixValue(context, ports["interaction_force_N"])
            inputs["range_valid"].FixValue(context, ports["range_valid"] if fresh else no_reading)
            if bubble_port is not None:
                bubble_port.FixValue(context, ports["bubble_shape"])
        if not fresh:
            stale += 1
        if perception is None:
            # Nothing perceived yet: nothing to compute the law from.
            publish(utime, brake.torque(state))
            safe += 1
            simulator.AdvanceTo(now_s + period_s)
            done = round(now_s / period_s) >= last_tick
            continue
        torque = torque_port.Eval(context).copy()
        controller_fault = controller_fault or fault_port.Eval(context)[0] > 0.5
        publish(utime, torque)
        last_command = (utime, torque)
        published = time.perf_counter()
        simulator.AdvanceTo(now_s + period_s)
        tick_times.append(time.perf_counter() - compute_start)
        ages.append(published - arrival)
        ticks += 1
        if published - arrival > period_s:
            misses += 1
        done = round(now_s / period_s) >= last_tick
    record = {
        "controller": controller_name,
        "rate_hz": 1.0 / period_s,
        "ticks": ticks,
        "deadline_misses": misses + skipped,
        "tick_time_s": _quantiles(tick_times),
        "status_age_s": _quantiles(ages),
        "faults": {
            "refused": dict(inbox.refused),
            "statuses_stepped_over": skipped,
            "statuses_repeated": inbox.repeated,
            "status_time_jumps": jumps,
            "status_lost_periods": lost,
            "perception_stale_ticks": stale,
            "safe_action_commands": safe,
            "controller_fault_latched": bool(controller_fault),
        },
        "finished": bool(done),
        "wall_time_s": time.perf_counter() - start,
    }
    (out_dir / "loop.json").write_text(json.dumps(record, indent=2) + "\n")
    return record
