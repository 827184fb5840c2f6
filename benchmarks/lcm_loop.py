"""The controller loop over LCM: msea-drake control against a real-time robot-sim.

Per round, interleaved, two runs, each in a fresh private network namespace
whose only link is loopback (``unshare --net --map-root-user``, multicast
routed to ``lo``, ``?ttl=0`` in the URL: no packet leaves the host):
``msea-drake robot-sim`` in real time (not lockstep) and the control loop of
``msea_drake.hardware.control.run_control`` for ``--duration`` s of robot
time, once with the real controller Diagram (``--controller``, default MSEA)
and once with the Python floor: the same Diagram with the ArmTaskController
and the stack's systems replaced by do-nothing Python systems of the same
ports, states, rates and feedthrough (``msea_drake.diagrams.floor``, through
``build_arm_controller_diagram(..., wrap_system=FloorSystem)``). The control
process is this script (``--child``), which calls ``run_control`` with that
builder; nothing else differs. The robot-sim is the same in both, but the
floor's torque is not a control law (the arm drifts, the brake may engage),
so its side of the run is not the same motion. A run whose last status
never gets answered ends by the loop's ``idle_exit_s`` (2 s): ``finished``
false and about 1950 ``status_lost_periods``, all after the run.

``--control-period S`` runs both processes at T_R = S (a scenario that
extends ``--scenario`` with ``robot.control_period_s`` and
``ssm.control_period_s``; T_R is also the plant step): a lower rate.

Prints one JSON object. Per variant (``controller``, ``floor``) each round's
loop record (``loop.json``'s ``rate_hz``, ``ticks``, ``deadline_misses``,
``tick_time_s``, ``status_age_s``, ``faults``) plus

- ``on_time_fraction`` = 1 - deadline_misses / (ticks +
  faults.statuses_stepped_over): deadline_misses counts the answered ticks
  whose command left more than T_R after its status arrived plus the
  statuses stepped over, so the denominator is every status that was due;
- ``robot_sim``: the station's ``realtime_factor`` and ``late_steps``
  (steps that ended after their wall-clock deadline), ``braked_s``;

and the medians over rounds. ``ratio_tick_p50_vs_floor`` is the median of
the rounds' controller / floor p50 tick time. ``sustainable_rate_hz``
is 1 / p99 tick time (the rate at which 99 % of ticks would fit);
``control_cpu_s_per_status`` the control process's CPU time from "ready"
to its end per status due (the wall-clock figures include the waits for
a shared core, this does not). After the timed rounds one more run per
variant is profiled (``--no-profile`` skips it): sections of a tick
(``perf_counter`` and ``thread_time`` around the status decode, the
perception callback, every ``FixValue``, the output ``Eval``\\s, the
command's ``ForcedPublish`` and ``AdvanceTo``; the LCM wait is
``lcm_handle_all`` minus the callbacks), wall and CPU microseconds per
answered tick (``AdvanceTo`` also steps over the missed statuses: its
``p50_us`` is one period's), and one run per variant under
``callback_split`` (CPU microseconds per control period of each Python
system's callbacks; ``--no-split`` skips it). The load average
goes with the numbers: on a shared 2-core host the robot-sim, the
controller and other jobs compete for the cores.
"""

import argparse
import dataclasses
import json
import os
import platform
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

URL = "udpm://239.255.76.67:7667?ttl=0"
_SETUP = "ip link set lo up && ip route add 239.0.0.0/8 dev lo"
#: bash: wait_ready FILE PID: until FILE has a "ready" line, PID exits or 120 s pass.
_WAIT_READY = (
    'wait_ready() { for _ in $(seq 1200); do grep -q ready "$1" 2>/dev/null && return 0; '
    'kill -0 "$2" 2>/dev/null || return 1; sleep 0.1; done; return 1; }'
)
VARIANTS = ("controller", "floor")


# ----------------------------------------------------------------------------
# The control process (--child), inside the namespace.


class _Sections:
    """Wall seconds and calls per labelled section."""

    def __init__(self):
        self.seconds = defaultdict(float)
        self.cpu_seconds = defaultdict(float)
        self.calls = defaultdict(int)
        self.samples = defaultdict(list)

    def timed(self, label, function, keep=False):
        clock, cpu_clock = time.perf_counter, time.thread_time

        def wrapper(*args, **kwargs):
            start, cpu_start = clock(), cpu_clock()
            try:
                return function(*args, **kwargs)
            finally:
                elapsed = clock() - start
                self.seconds[label] += elapsed
                self.cpu_seconds[label] += cpu_clock() - cpu_start
                self.calls[label] += 1
                if keep:
                    self.samples[label].append(elapsed)

        return wrapper


class _Proxy:
    """Forwards everything to ``target`` but the methods set on it."""

    def __init__(self, target):
        self._target = target

    def __getattr__(self, name):
        return getattr(self._target, name)


def _instrument_control(control, sections: _Sections) -> None:
    """Wraps the calls of ``run_control``'s loop in timed sections (module doc)."""
    from pydrake.systems.analysis import Simulator

    control.decode_status = sections.timed("decode_status", control.decode_status, keep=True)
    control._Inbox.on_perception = sections.timed(
        "perception_callback", control._Inbox.on_perception, keep=True
    )
    control._Inbox.on_status = sections.timed("status_callback", control._Inbox.on_status)
    control.handle_all = sections.timed("lcm_handle_all", control.handle_all)
    build = control.build_arm_controller_diagram

    def port_proxy(port, eval_label):
        proxy = _Proxy(port)
        if hasattr(port, "FixValue"):
            proxy.FixValue = sections.timed("fix_value", port.FixValue)
        proxy.Eval = sections.timed(eval_label, port.Eval, keep=True)
        return proxy

    def build_proxy(*args, **kwargs):
        built = build(*args, **kwargs)
        diagram = _Proxy(built.diagram)
        diagram.GetInputPort = lambda name: port_proxy(built.diagram.GetInputPort(name), "eval")
        diagram.GetOutputPort = lambda name: port_proxy(
            built.diagram.GetOutputPort(name), f"eval_{name}"
        )
        diagram.real = built.diagram
        return dataclasses.replace(built, diagram=diagram)

    def simulator_proxy(diagram):
        simulator = Simulator(diagram.real)
        proxy = _Proxy(simulator)
        proxy.AdvanceTo = sections.timed("advance_to", simulator.AdvanceTo, keep=True)
        return proxy

    add_publisher = control.add_command_publisher

    def publisher_proxy(*args, **kwargs):
        publisher = add_publisher(*args, **kwargs)
        proxy = _Proxy(publisher)
        proxy.ForcedPublish = sections.timed("publish", publisher.ForcedPublish, keep=True)
        return proxy

    control.build_arm_controller_diagram = build_proxy
    control.Simulator = simulator_proxy
    control.add_command_publisher = publisher_proxy


def _section_table(sections: _Sections, ticks: int) -> dict:
    """Microseconds and calls per answered tick, per section; p50/p99 of the kept ones."""
    table = {}
    for label, seconds in sorted(sections.seconds.items()):
        row = {
            "us_per_tick": 1e6 * seconds / max(ticks, 1),
            "cpu_us_per_tick": 1e6 * sections.cpu_seconds[label] / max(ticks, 1),
            "calls_per_tick": sections.calls[label] / max(ticks, 1),
        }
        samples = sorted(sections.samples.get(label, ()))
        if samples:
            row["p50_us"] = 1e6 * samples[len(samples) // 2]
            row["p99_us"] = 1e6 * samples[min(len(samples) - 1, int(0.99 * len(samples)))]
        table[label] = row
    callbacks = sum(sections.seconds[label] for label in ("status_callback", "perception_callback"))
    table["lcm_wait_and_dispatch"] = {
        "us_per_tick": 1e6 * (sections.seconds["lcm_handle_all"] - callbacks) / max(ticks, 1)
    }
    return table


def _child(args) -> int:
    import functools

    import msea_drake.hardware.control as control
    from msea_drake.diagrams.floor import FloorSystem
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    scenario = load_arm_scenario(args.scenario).with_values({"duration_s": args.duration})
    if args.variant == "floor":
        control.build_arm_controller_diagram = functools.partial(
            control.build_arm_controller_diagram, wrap_system=FloorSystem
        )
    sections = None
    split = None
    if args.mode == "sections":
        sections = _Sections()
        _instrument_control(control, sections)
    out = Path(args.out)

    cpu_start = []

    def ready():
        # The loop starts: the split counts from here, not from the build.
        if split is not None:
            split.reset()
        cpu_start.append(time.process_time())
        print("control: ready", flush=True)

    def run():
        return control.run_control(
            scenario,
            args.controller,
            lcm_url=URL,
            duration_s=args.duration,
            out_dir=out,
            on_ready=ready,
        )

    if args.mode == "split":
        from callback_split import instrumented, split_per_tick

        import msea_drake.diagrams.msea_stack  # noqa: F401  (the systems' modules first)

        with instrumented() as split:
            record = run()
            cpu_s = time.process_time() - cpu_start[0]
        # Per control period (answered or stepped over): each one runs the
        # Diagram's discrete updates, a behind loop answers fewer of them.
        periods = record["ticks"] + record["faults"]["statuses_stepped_over"]
        table = split_per_tick(split, periods, cpu_s)
        (out / "profile.json").write_text(json.dumps(table) + "\n")
    else:
        record = run()
    statuses = record["ticks"] + record["faults"]["statuses_stepped_over"]
    cpu = {
        "loop_cpu_s": time.process_time() - cpu_start[0],
        "cpu_s_per_status": (time.process_time() - cpu_start[0]) / max(statuses, 1),
    }
    (out / "cpu.json").write_text(json.dumps(cpu) + "\n")
    if sections is not None:
        (out / "profile.json").write_text(
            json.dumps(_section_table(sections, record["ticks"])) + "\n"
        )
    return 0


# ----------------------------------------------------------------------------
# The parent: rounds in namespaces.


def _namespace_run(folder: Path, variant: str, args, mode: str) -> dict:
    """One robot-sim + control run in a fresh namespace; its records."""
    folder.mkdir(parents=True, exist_ok=True)
    python = sys.executable
    script = Path(__file__).resolve()
    limit = int(60 + 10 * args.duration)
    body = f"""set -u
{_SETUP}
{_WAIT_READY}
cd {folder}
timeout {limit} {python} {script} --child --variant {variant} --mode {mode} \\
  --controller {args.controller} --scenario {args.scenario} --duration {args.duration} \\
  --out ctl > ctl.log 2>&1 &
ctl=$!
wait_ready ctl.log $ctl || echo "control not ready"
timeout {limit} {python} -m msea_drake.cli robot-sim --scenario {args.scenario} \\
  --lcm-url '{URL}' --duration {args.duration} --out sim > sim.log 2>&1
echo "robot-sim exit $?"
wait $ctl
echo "control exit $?"
"""
    process = subprocess.Popen(
        ["unshare", "--net", "--map-root-user", "bash", "-c", body],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    try:
        output, _ = process.communicate(timeout=2 * limit + 60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    output = output.decode()
    if "robot-sim exit 0" not in output or "control exit 0" not in output:
        logs = "".join(
            (folder / name).read_text()[-2000:]
            for name in ("ctl.log", "sim.log")
            if (folder / name).exists()
        )
        raise RuntimeError(f"{variant} run failed: {output.strip()} {logs}")
    loop = json.loads((folder / "ctl" / "loop.json").read_text())
    station = json.loads((folder / "sim" / "summary.json").read_text())["station"]
    profile = folder / "ctl" / "profile.json"
    return {
        "cpu": json.loads((folder / "ctl" / "cpu.json").read_text()),
        "loop": loop,
        "station": station,
        "profile": json.loads(profile.read_text()) if profile.exists() else None,
    }


def _round_record(run: dict) -> dict:
    loop, station = run["loop"], run["station"]
    stepped = loop["faults"]["statuses_stepped_over"]
    due = loop["ticks"] + stepped
    record = {key: loop[key] for key in ("rate_hz", "ticks", "deadline_misses")}
    record["on_time_fraction"] = 1.0 - loop["deadline_misses"] / due if due else None
    for key in ("tick_time_s", "status_age_s", "faults", "finished", "wall_time_s"):
        record[key] = loop[key]
    p99 = loop["tick_time_s"]["p99"]
    record["sustainable_rate_hz"] = 1.0 / p99 if p99 else None
    # The control process's CPU from "ready" to its end (loop.json's
    # wall-clock figures include the waits for a shared core), per status
    # due (answered or stepped over); the end's wait for a lost last status
    # costs little CPU.
    record["control_cpu_s_per_status"] = run["cpu"]["cpu_s_per_status"]
    record["robot_sim"] = {
        key: station[key]
        for key in ("realtime_factor", "late_steps", "braked_s", "commands_received")
    }
    return record


def _with_period(scenario: str, period_s: float, folder: Path) -> Path:
    """A scenario YAML that extends ``scenario`` with T_R = ``period_s``."""
    import msea_drake

    base = Path(scenario)
    if not base.is_file():
        name = scenario if scenario.endswith(".yaml") else f"{scenario}.yaml"
        base = Path(msea_drake.__file__).parent / "scenarios" / name
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"scenario_T{period_s:g}.yaml"
    path.write_text(
        f"extends: {base.resolve()}\n"
        f"robot:\n  control_period_s: {period_s!r}\n"
        f"ssm:\n  control_period_s: {period_s!r}\n"
    )
    return path


def _median(values):
    values = [value for value in values if value is not None]
    return statistics.median(values) if values else None


def _medians(rounds: list) -> dict:
    return {
        "on_time_fraction": _median([r["on_time_fraction"] for r in rounds]),
        "deadline_misses": _median([r["deadline_misses"] for r in rounds]),
        "tick_time_p50_s": _median([r["tick_time_s"]["p50"] for r in rounds]),
        "tick_time_p99_s": _median([r["tick_time_s"]["p99"] for r in rounds]),
        "tick_time_max_s": _median([r["tick_time_s"]["max"] for r in rounds]),
        "status_age_p50_s": _median([r["status_age_s"]["p50"] for r in rounds]),
        "status_age_p99_s": _median([r["status_age_s"]["p99"] for r in rounds]),
        "sustainable_rate_hz": _median([r["sustainable_rate_hz"] for r in rounds]),
        "control_cpu_s_per_status": _median([r["control_cpu_s_per_status"] for r in rounds]),
        "robot_sim_realtime_factor": _median([r["robot_sim"]["realtime_factor"] for r in rounds]),
        "robot_sim_late_steps": _median([r["robot_sim"]["late_steps"] for r in rounds]),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None, help="robot s (default 5)")
    parser.add_argument("--repeats", type=int, default=None, help="interleaved rounds (default 3)")
    parser.add_argument("--controller", default="MSEA", help="controller of the table (MSEA)")
    parser.add_argument("--scenario", default="arm", help="arm scenario (default arm)")
    parser.add_argument(
        "--control-period",
        type=float,
        default=None,
        help="T_R in s for both processes (robot and ssm control_period_s; default the "
        "scenario's 0.001): a lower rate, e.g. 0.005 for 200 Hz",
    )
    parser.add_argument("--quick", action="store_true", help="2 s, 1 round, no profile, no split")
    parser.add_argument("--no-profile", action="store_true", help="skip the sectioned runs")
    parser.add_argument("--no-split", action="store_true", help="skip the callback_split runs")
    parser.add_argument("--keep", type=Path, default=None, help="keep the runs' folders here")
    # The control process of one run (inside the namespace).
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--variant", choices=VARIANTS, default="controller", help=argparse.SUPPRESS)
    parser.add_argument(
        "--mode", choices=("timed", "sections", "split"), default="timed", help=argparse.SUPPRESS
    )
    parser.add_argument("--out", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return _child(args)
    if args.duration is None:
        args.duration = 2.0 if args.quick else 5.0
    repeats = args.repeats if args.repeats is not None else (1 if args.quick else 3)
    profile = not (args.quick or args.no_profile)
    split = not (args.quick or args.no_split)
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="lcm_loop_") as temporary:
        root = args.keep or Path(temporary)
        if args.control_period is not None:
            args.scenario = str(_with_period(args.scenario, args.control_period, root))
        rounds = {variant: [] for variant in VARIANTS}
        ratios = []
        for index in range(max(repeats, 1)):
            # Alternate which variant goes first.
            order = VARIANTS if index % 2 == 0 else VARIANTS[::-1]
            for variant in order:
                run = _namespace_run(root / f"round{index}" / variant, variant, args, "timed")
                rounds[variant].append(_round_record(run))
            controller_p50 = rounds["controller"][-1]["tick_time_s"]["p50"]
            floor_p50 = rounds["floor"][-1]["tick_time_s"]["p50"]
            if controller_p50 and floor_p50:
                ratios.append(controller_p50 / floor_p50)
        profiles = {}
        for mode, wanted in (("sections", profile), ("split", split)):
            if not wanted:
                continue
            profiles[mode] = {}
            for variant in VARIANTS:
                run = _namespace_run(root / mode / variant, variant, args, mode)
                profiles[mode][variant] = {
                    "tick_time_s": run["loop"]["tick_time_s"],
                    "ticks": run["loop"]["ticks"],
                    "statuses_stepped_over": run["loop"]["faults"]["statuses_stepped_over"],
                    "cpu_s_per_status": run["cpu"]["cpu_s_per_status"],
                    "table": run["profile"],
                }
    from msea_drake.summary_json import drake_version

    print(
        json.dumps(
            {
                "scenario": args.scenario,
                "control_period_s": args.control_period,
                "controller": args.controller,
                "duration_s": args.duration,
                "repeats": max(repeats, 1),
                "lcm_url": URL,
                "robot_sim_mode": "real time",
                "variants": {
                    variant: {"median": _medians(rounds[variant]), "rounds": rounds[variant]}
                    for variant in VARIANTS
                },
                "ratio_tick_p50_vs_floor": _median(ratios),
                "profile": profiles or None,
                "load_average_before": list(load_before),
                "load_average_after": list(os.getloadavg()),
                "cpus": os.cpu_count(),
                "python": platform.python_version(),
                "drake": drake_version(),
                "goals": {"rate_hz": 1000.0, "on_time_fraction": 0.99},
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
