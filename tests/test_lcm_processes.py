"""The controller and the station as two processes over LCM (docs/hardware.md).

Every test runs its processes inside a private network namespace whose only
link is loopback (``unshare --net --map-root-user``, multicast routed to
``lo``), with ``?ttl=0`` in the URL as well: no packet can leave the host. A
test is skipped, with the reason, where namespaces are not available. Every
process has a timeout, and the whole namespace is killed in a finaliser.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from msea_drake.scenes.arm.diagram import build_arm_diagram
from msea_drake.scenes.arm.run_log import simulate_arm
from msea_drake.scenes.arm.scenario import load_arm_scenario

URL = "udpm://239.255.76.67:7667?ttl=0"
_PYTHON = f"{sys.executable} -m msea_drake.cli"
_SETUP = "ip link set lo up && ip route add 239.0.0.0/8 dev lo"
#: bash: wait_ready FILE: until FILE has a "ready" line (at most 120 s).
_WAIT_READY = (
    'wait_ready() { for _ in $(seq 1200); do grep -q ready "$1" 2>/dev/null && return 0; '
    "sleep 0.1; done; return 1; }"
)


def _namespace_reason() -> str | None:
    """None if a loopback-only network namespace can be made here, else why not."""
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return "unshare or ip is not installed (.ci/install_netns.sh installs them)"
    try:
        result = subprocess.run(
            ["unshare", "--net", "--map-root-user", "bash", "-c", _SETUP],
            capture_output=True,
            timeout=20,
        )
    except (OSError, subprocess.TimeoutExpired) as error:
        return f"unshare failed: {error}"
    if result.returncode != 0:
        return f"unshare failed: {result.stderr.decode().strip()}"
    return None


_REASON = _namespace_reason()
if _REASON is not None:
    print(f"tests/test_lcm_processes.py skipped: {_REASON}")
pytestmark = pytest.mark.skipif(_REASON is not None, reason=str(_REASON))


@pytest.fixture
def namespace(tmp_path):
    """``run(script, timeout_s)``: a bash script in a fresh loopback-only namespace."""
    started = []

    def run(script: str, timeout_s: float) -> str:
        body = f"set -u\n{_SETUP}\n{_WAIT_READY}\ncd {tmp_path}\n{textwrap.dedent(script)}"
        process = subprocess.Popen(
            ["unshare", "--net", "--map-root-user", "bash", "-c", body],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        started.append(process)
        output, _ = process.communicate(timeout=timeout_s)
        return output.decode()

    yield run
    for process in started:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def _json(path) -> dict:
    return json.loads(path.read_text())


def test_lockstep_over_lcm_matches_in_process_and_msea_halves_ic(namespace, tmp_path):
    duration_s = 3.0
    output = namespace(
        f"""
        for c in IC MSEA; do
          timeout 240 {_PYTHON} robot-sim --lcm-url '{URL}' --duration {duration_s} \\
            --out $c/sim --lockstep --name $c > $c.sim.log 2>&1 &
          sim=$!
          timeout 240 {_PYTHON} control --lcm-url '{URL}' --duration {duration_s} \\
            --controller $c --out $c/ctl > $c.ctl.log 2>&1
          echo "control $c exit $?"
          wait $sim
          echo "robot-sim $c exit $?"
        done
        """,
        timeout_s=600,
    )
    for controller in ("IC", "MSEA"):
        assert f"control {controller} exit 0" in output, output
        assert f"robot-sim {controller} exit 0" in output, output
    scenario = load_arm_scenario("arm")
    remote = {}
    for controller in ("IC", "MSEA"):
        summary = _json(tmp_path / controller / "sim" / "summary.json")
        loop = _json(tmp_path / controller / "ctl" / "loop.json")
        # Lockstep: every status answered, nothing braked, no fault.
        assert summary["station"]["commands_received"] == round(duration_s / 1e-3)
        assert summary["station"]["braked_s"] == 0.0
        assert loop["finished"] and loop["ticks"] == round(duration_s / 1e-3)
        assert loop["faults"]["refused"] == {}
        assert loop["faults"]["safe_action_commands"] == 0
        metrics = summary["controllers"][controller]
        remote[controller] = metrics
        # The arm job's verdict, from the station's own logs.
        assert summary["health"] == {controller: "healthy"}
        local = simulate_arm(build_arm_diagram(scenario, controller), duration_s=duration_s)
        # The one difference from the in-process diagram: the station sends
        # F_I before it has the tick's torque (the in-process plant's contact
        # force already includes it), which moves the FSM's contact tick by
        # at most one period. Measured: the peaks agree to 1e-4.
        assert metrics["peak_interaction_force_N"] == pytest.approx(
            float(local.contact_force_N.max()), rel=1e-3
        )
        local_rmse = float(np.sqrt(np.mean(local.tcp_error_m**2)))
        assert metrics["tracking_rmse_m"] == pytest.approx(local_rmse, rel=1e-3)
        assert metrics["contact_intervals_s"], "the hand must be touched within 3 s"
    # The paper's claim over LCM, as in process (docs/arm.md: 0.26 on seed 0).
    ratio = remote["MSEA"]["peak_interaction_force_N"] / remote["IC"]["peak_interaction_force_N"]
    assert ratio <= 0.5


def test_a_controller_that_stops_leaves_the_station_braking_and_a_new_one_resumes(
    namespace, tmp_path
):
    output = namespace(
        f"""
        timeout 240 {_PYTHON} robot-sim --lcm-url '{URL}' --duration 6 --out sim \\
          > sim.log 2>&1 &
        sim=$!
        timeout 120 {_PYTHON} control --lcm-url '{URL}' --duration 1.0 --out first \\
          > first.log 2>&1
        echo "first exit $?"
        timeout 120 {_PYTHON} control --lcm-url '{URL}' --duration 6 --out second \\
          --max-wall 120 > second.log 2>&1
        echo "second exit $?"
        wait $sim
        echo "robot-sim exit $?"
        """,
        timeout_s=300,
    )
    assert "first exit 0" in output and "robot-sim exit 0" in output, output
    assert "second exit 0" in output, output
    station = _json(tmp_path / "sim" / "summary.json")["station"]
    intervals = station["brake_intervals_s"]
    # Braked after the first controller stopped (commands older than
    # expire_s = 0.1 s), and released when the second one answered: a brake
    # interval that starts after 1 s ends before the run does. (Whether it
    # also braked before the first command depends on which process was
    # ready first.)
    after_first = [start for start, _ in intervals if start >= 1.0]
    assert after_first, intervals
    assert any(end < 6.0 - 0.01 for start, end in intervals if start >= 1.0), intervals
    assert station["final_state_finite"]
    first = _json(tmp_path / "first" / "loop.json")
    assert first["finished"] and first["ticks"] > 0


def test_a_killed_controller_leaves_the_station_braked_to_rest(namespace, tmp_path):
    output = namespace(
        f"""
        timeout 240 {_PYTHON} robot-sim --lcm-url '{URL}' --duration 8 --out sim \\
          > sim.log 2>&1 &
        sim=$!
        {_PYTHON} control --lcm-url '{URL}' --duration 8 --out ctl > ctl.log 2>&1 &
        ctl=$!
        wait_ready ctl.log && wait_ready sim.log
        sleep 3
        kill -9 $ctl
        wait $sim
        echo "robot-sim exit $?"
        """,
        timeout_s=300,
    )
    assert "robot-sim exit 0" in output, output
    summary = _json(tmp_path / "sim" / "summary.json")
    station = summary["station"]
    assert station["commands_received"] > 0
    last_start, last_end = station["brake_intervals_s"][-1]
    # Braking from the kill to the end, long enough to stop (tau = 0.05 s).
    assert last_end == pytest.approx(8.0)
    assert last_end - last_start > 0.3
    assert station["final_state_finite"]
    # At rest and held after the kill: within 0.5 s (10 time constants) when
    # nothing touches the arm, later when the person is pushing it at that
    # moment (seen: 1.04 s); the person may also push the held arm later, so
    # the final speed is not asserted.
    hold_after_s = station["brake_hold_after_s"][-1]
    assert hold_after_s is not None and hold_after_s < 2.0
    assert summary["controllers"]["remote"]["all_finite"]


def test_a_killed_station_leaves_the_controller_finishing_safely(namespace, tmp_path):
    output = namespace(
        f"""
        {_PYTHON} robot-sim --lcm-url '{URL}' --duration 20 --out sim > sim.log 2>&1 &
        sim=$!
        timeout 120 {_PYTHON} control --lcm-url '{URL}' --duration 20 --out ctl \\
          > ctl.log 2>&1 &
        ctl=$!
        wait_ready ctl.log && wait_ready sim.log
        sleep 3
        kill -9 $sim
        wait $ctl
        echo "control exit $?"
        """,
        timeout_s=300,
    )
    assert "control exit 0" in output, output
    loop = _json(tmp_path / "ctl" / "loop.json")
    assert not loop["finished"]
    assert loop["ticks"] > 0
    # Status loss: the brake was commanded, the lost periods counted.
    assert loop["faults"]["status_lost_periods"] > 0
    assert loop["faults"]["safe_action_commands"] > 0


_INJECT = """
import sys, time
import numpy as np
from drake import lcmt_panda_command, lcmt_panda_status
from pydrake.lcm import DrakeLcm

lcm = DrakeLcm(sys.argv[1])
def status(**changes):
    message = lcmt_panda_status()
    message.num_joints = 7
    for name in ("joint_position", "joint_position_desired", "joint_velocity",
                 "joint_velocity_desired", "joint_acceleration_desired", "joint_torque",
                 "joint_torque_desired", "joint_torque_external"):
        setattr(message, name, [0.0] * 7)
    for name, value in changes.items():
        setattr(message, name, value)
    return message.encode()
def command(torque):
    message = lcmt_panda_command()
    message.num_joint_torque = 7
    message.joint_torque = torque
    message.control_mode_expected = 4
    message.utime = 10**12
    return message.encode()
time.sleep(float(sys.argv[2]))
def send(channel, data):
    lcm.Publish(channel, data)
    time.sleep(0.003)  # spread out: a UDP socket buffer drops bursts
for _ in range(60):
    send("PANDA_STATUS", b"garbage")
    send("PANDA_STATUS", status(utime=10**12, joint_position=[float("nan")] * 7))
    send("PANDA_STATUS", status(utime=1, num_joints=6, joint_position=[0.0] * 6,
         **{n: [0.0] * 6 for n in ("joint_position_desired", "joint_velocity",
            "joint_velocity_desired", "joint_acceleration_desired", "joint_torque",
            "joint_torque_desired", "joint_torque_external")}))
    send("PANDA_STATUS", status(utime=1))
    send("PANDA_COMMAND", b"\\x00\\x01")
    send("PANDA_COMMAND", command([1e6] * 7))
    send("PANDA_COMMAND", command([float("nan")] * 7))
    send("MSEA_PERCEPTION", b"zz")
"""


def test_garbage_on_every_channel_is_refused_counted_and_survived(namespace, tmp_path):
    (tmp_path / "inject.py").write_text(_INJECT)
    output = namespace(
        f"""
        timeout 240 {_PYTHON} robot-sim --lcm-url '{URL}' --duration 5 --out sim \\
          > sim.log 2>&1 &
        sim=$!
        timeout 240 {_PYTHON} control --lcm-url '{URL}' --duration 5 --out ctl \\
          --max-wall 200 > ctl.log 2>&1 &
        ctl=$!
        wait_ready ctl.log && wait_ready sim.log
        timeout 60 {sys.executable} inject.py '{URL}' 1 > inject.log 2>&1
        echo "inject exit $?"
        wait $ctl
        echo "control exit $?"
        wait $sim
        echo "robot-sim exit $?"
        """,
        timeout_s=300,
    )
    assert "inject exit 0" in output, output
    assert "control exit 0" in output and "robot-sim exit 0" in output, output
    refused = _json(tmp_path / "ctl" / "loop.json")["faults"]["refused"]
    for reason in (
        "status garbage",
        "status not finite",
        "status num_joints",
        "status old utime",
        "perception garbage",
    ):
        assert refused.get(reason, 0) > 0, refused
    summary = _json(tmp_path / "sim" / "summary.json")
    station_refused = summary["station"]["commands_refused"]
    for reason in ("command garbage", "command beyond the effort limits", "command not finite"):
        assert station_refused.get(reason, 0) > 0, station_refused
    assert summary["controllers"]["remote"]["all_finite"]
    assert summary["station"]["final_state_finite"]


_WALL_CLOCK_ROBOT = """
import json, sys, time
import numpy as np
from drake import lcmt_panda_command, lcmt_panda_status
from pydrake.lcm import DrakeLcm
from msea_drake.hardware.messages import PerceptionCodec
from msea_drake.scenes.arm.contract import station_contract
from msea_drake.scenes.arm.scenario import load_arm_scenario
from msea_drake.systems.range_sensor import CLOSEST_PAIR_SIZE

# A robot whose status utime is the wall clock (us since the epoch), as
# drake-franka-driver stamps it, at rest at the scenario's home, with the
# person far away; once, its clock jumps an hour ahead.
lcm = DrakeLcm(sys.argv[1])
scenario = load_arm_scenario("arm")
contract = station_contract(scenario)
codec = PerceptionCodec(contract.obstacle_names, contract.bubble_shape)
count = len(contract.obstacle_names)
answers = {}
lcm.Subscribe("PANDA_COMMAND", lambda data: answers.setdefault(
    lcmt_panda_command.decode(data).utime, lcmt_panda_command.decode(data)))
home = json.loads(sys.argv[2])
epoch_us = 1_767_000_000_000_000
pairs = np.zeros(CLOSEST_PAIR_SIZE * count)
answered = 0
for k in range(400):
    utime = epoch_us + 1000 * k + (3_600_000_000 if k >= 200 else 0)
    lcm.Publish("MSEA_PERCEPTION", codec.encode(
        utime, [0.5] * count, [1.0] * count, pairs, None, [0.0, 0.0, 0.0]).encode())
    status = lcmt_panda_status()
    status.utime = utime
    status.num_joints = 7
    for name in ("joint_position_desired", "joint_velocity", "joint_velocity_desired",
                 "joint_acceleration_desired", "joint_torque", "joint_torque_desired",
                 "joint_torque_external"):
        setattr(status, name, [0.0] * 7)
    status.joint_position = home
    deadline = time.time() + 10.0
    lcm.Publish("PANDA_STATUS", status.encode())
    repeat = time.time() + 0.05
    while utime not in answers and time.time() < deadline:
        lcm.HandleSubscriptions(5)
        if time.time() >= repeat:  # a dropped datagram: send it again
            lcm.Publish("PANDA_STATUS", status.encode())
            repeat += 0.05
    if utime in answers:
        answered += 1
        torque = answers[utime].joint_torque
        assert all(abs(t) < 1e3 for t in torque), torque
print(json.dumps({"answered": answered}))
"""


def test_a_robot_on_the_wall_clock_is_answered_and_a_clock_jump_is_not_stepped_through(
    namespace, tmp_path
):
    """drake-franka-driver stamps statuses with the wall clock, not from 0."""
    scenario = load_arm_scenario("arm")
    from msea_drake.scenes.arm.scene_config import scene_config

    home = list(scene_config(scenario).robot_initial_position_rad)
    (tmp_path / "robot.py").write_text(_WALL_CLOCK_ROBOT)
    output = namespace(
        f"""
        timeout 240 {_PYTHON} control --lcm-url '{URL}' --duration 0.4 --out ctl \\
          --max-wall 200 > ctl.log 2>&1 &
        ctl=$!
        wait_ready ctl.log
        timeout 240 {sys.executable} robot.py '{URL}' '{json.dumps(home)}' > robot.log 2>&1
        echo "robot exit $?"
        wait $ctl
        echo "control exit $?"
        cat robot.log
        """,
        timeout_s=300,
    )
    assert "robot exit 0" in output and "control exit 0" in output, output
    answered = json.loads(output.strip().splitlines()[-1])["answered"]
    loop = _json(tmp_path / "ctl" / "loop.json")
    # Every status answered with its own utime; the hour's jump taken as the
    # next tick, not stepped through (3.6e6 ticks).
    assert answered == 400, output
    assert loop["faults"]["status_time_jumps"] == 1
    assert loop["finished"] and loop["ticks"] == 400


_LATE_COMMANDER = """
import sys, time
from drake import lcmt_panda_command, lcmt_panda_status
from pydrake.lcm import DrakeLcm

# Answers every status at once, but as if 10 ms late: the utime it answers is
# 10 ms old, and its torque is zero (applied, it would let the arm fall).
lcm = DrakeLcm(sys.argv[1])
def answer(data):
    status = lcmt_panda_status.decode(data)
    command = lcmt_panda_command()
    command.utime = status.utime - 10_000
    command.num_joint_torque = status.num_joints
    command.joint_torque = [0.0] * status.num_joints
    command.control_mode_expected = 4
    lcm.Publish("PANDA_COMMAND", command.encode())
lcm.Subscribe("PANDA_STATUS", answer)
end = time.time() + float(sys.argv[2])
while time.time() < end:
    lcm.HandleSubscriptions(10)
"""


def test_commands_that_answer_old_statuses_are_not_applied(namespace, tmp_path):
    (tmp_path / "late.py").write_text(_LATE_COMMANDER)
    output = namespace(
        f"""
        timeout 120 {sys.executable} late.py '{URL}' 60 > late.log 2>&1 &
        late=$!
        timeout 240 {_PYTHON} robot-sim --lcm-url '{URL}' --duration 2 --out sim \\
          > sim.log 2>&1
        echo "robot-sim exit $?"
        kill $late
        """,
        timeout_s=300,
    )
    assert "robot-sim exit 0" in output, output
    station = _json(tmp_path / "sim" / "summary.json")["station"]
    assert station["commands_received"] > 100
    # Every command was 10 ms behind its status (> max_command_age_s = 5 ms):
    # none was applied, the station braked throughout and held the arm.
    assert station["steps_braked_for_old_commands"] >= station["commands_received"] - 5
    assert station["braked_s"] == pytest.approx(2.0)
    assert station["final_speed_rad_per_s"] < 0.01
