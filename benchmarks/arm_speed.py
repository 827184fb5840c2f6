"""Wall time of the arm scenario: the MSEA arm diagram vs a C++ InverseDynamicsController.

The baseline (``build_arm_cpp_reference_diagram``) is the same scene (Panda,
table, human hand and forearm on their paths, hydroelastic contact), the same
range sensor with its random sources, the TCP reference source and the same
loggers; only the Python systems of the arm stack (ArmTaskController,
PerceptionEstimator, StageFsm, TankImpedanceController) are replaced by
Drake's C++ ``InverseDynamicsController`` tracking the same reference as a
joint trajectory (inverse kinematics along it). The two run interleaved, so
machine load affects both alike.

Prints one JSON line: ``ratio_vs_cpp`` (median over ``--repeats`` rounds of
MSEA wall time / baseline wall time of the same round), ``realtime_factor``
(simulated / median MSEA wall time, hydroelastic contact),
``cpp_realtime_factor`` (the same for the baseline: how fast the host was),
``controller_ticks_per_step``, the medians, the same from CPU time
(``msea_cpu_s``, ``cpu_realtime_factor``: less sensitive to the wait for a
shared core), ``ratio_vs_python_floor`` against the Python floor (the same
diagram with the ArmTaskController and the stack's systems replaced by
do-nothing Python systems, ``msea_drake.diagrams.floor``), ``split``: where
a tick's CPU time goes in one more instrumented run of the MSEA diagram and
of the floor (``callback_split``: per Python system each callback's calls per
tick and exclusive microseconds, its input ports' evaluation as
``input:<port>``, and the rest: the plant, SceneGraph, the C++ systems, the
Simulator; ``--no-split`` skips it), the scenario
(``--scenario``, default ``arm.yaml``; e.g.
``arm_whole_body``), its obstacles and range-sensor pairs, the load average,
the Python and drake versions and the goals.
"""

import argparse
import json
import os
import platform
import statistics
import time

from callback_split import instrumented, split_per_tick, timed_advance
from pydrake.systems.analysis import Simulator

from msea_drake.controllers.registry import MSEA
from msea_drake.diagrams.floor import FloorSystem
from msea_drake.diagrams.run import start_run
from msea_drake.scenes.arm.diagram import (
    build_arm_cpp_reference_diagram,
    build_arm_diagram,
    simulate_arm,
)
from msea_drake.scenes.arm.scenario import load_arm_scenario
from msea_drake.summary_json import drake_version


def _cpp_wall_s(scenario, duration_s: float) -> float:
    diagram, arm = build_arm_cpp_reference_diagram(scenario)
    simulator = Simulator(diagram)
    arm.set_initial_state(simulator.get_mutable_context())
    start = time.perf_counter()
    simulator.AdvanceTo(duration_s)
    return time.perf_counter() - start


def _floor_run_s(scenario, duration_s: float) -> tuple[float, float]:
    """(wall, CPU) seconds of the Python floor: the same diagram with the
    ArmTaskController and the stack's systems replaced by do-nothing Python
    systems of the same ports, states, rates and feedthrough."""
    built = build_arm_diagram(scenario, MSEA, wrap_system=FloorSystem)
    # Seeded like the MSEA run (simulate_arm): the same sensor noise.
    simulator = start_run(built, scenario.seed, False)
    wall, cpu = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(duration_s)
    return time.perf_counter() - wall, time.process_time() - cpu


def _msea_run(scenario, duration_s: float):
    """(log, CPU seconds) of one MSEA run; the diagram is built outside the timing."""
    built = build_arm_diagram(scenario, MSEA)
    start = time.process_time()
    log = simulate_arm(built, duration_s=duration_s)
    return built, log, time.process_time() - start


def _split(scenario, duration_s: float, wrap_system=None) -> dict:
    """The per-system table (``callback_split``) of one instrumented run."""
    with instrumented() as split:
        built = build_arm_diagram(scenario, MSEA, wrap_system=wrap_system)
        simulator = start_run(built, scenario.seed, False)
        simulator.Initialize()
        split.reset()
        cpu_s = timed_advance(simulator, duration_s)
    ticks = round(duration_s / scenario.robot.control_period_s)
    return split_per_tick(split, ticks, cpu_s)


def _realtime_goal(camera, obstacles) -> float:
    """The real-time factor the docs hold the scenario to.

    With the depth camera 0.25 (docs/perception.md, 320x240 at 30 Hz); a
    person of more than the hand and forearm (the whole body, 11 parts:
    docs/people.md) 0.8; otherwise 1.0.
    """
    if camera is not None:
        return 0.25
    return 0.8 if len(obstacles) > 2 else 1.0


def _camera_figures(sensor, msea_wall_s: float) -> dict | None:
    """The depth camera's share of the last MSEA run, or None (geometry sensor).

    ``render_ms_per_frame`` is the RgbdSensor's depth and label images (two
    render passes), ``processing_ms_per_frame`` the rest of a frame (noise,
    deprojection, ranges, shape fits); medians over the run's frames. The
    shares are of the MSEA run's wall time.
    """
    render_s = getattr(sensor, "render_times_s", None)
    if render_s is None:
        return None
    process_s = sensor.process_times_s
    # The first frame of each render pass sets VTK up (~0.25 s).
    steady_render = render_s[1:] or render_s
    steady_process = process_s[1:] or process_s
    return {
        "frames": len(render_s),
        "render_ms_per_frame": 1e3 * statistics.median(steady_render),
        "processing_ms_per_frame": 1e3 * statistics.median(steady_process),
        "render_share_of_wall": sum(render_s) / msea_wall_s,
        "processing_share_of_wall": sum(process_s) / msea_wall_s,
        "goal_realtime_factor": 0.25,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="interleaved rounds (>= 3)")
    parser.add_argument("--duration", type=float, default=None, help="simulated s (default 6)")
    parser.add_argument(
        "--scenario", default=None, help="arm scenario YAML or packaged name (default arm.yaml)"
    )
    parser.add_argument(
        "--no-split", action="store_true", help="skip the per-system split (two more runs)"
    )
    # The split is on by default; the flag of the older docs still parses.
    parser.add_argument("--split", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    scenario = load_arm_scenario(args.scenario)
    duration_s = scenario.duration_s if args.duration is None else args.duration
    msea, msea_cpu, cpp, ratios = [], [], [], []
    floor, floor_ratios, floor_cpu_ratios = [], [], []
    ticks_per_step = None
    for _ in range(max(args.repeats, 1)):
        cpp_s = _cpp_wall_s(scenario, duration_s)
        floor_s, floor_cpu_s = _floor_run_s(scenario, duration_s)
        built, log, cpu_s = _msea_run(scenario, duration_s)
        floor.append(floor_s)
        floor_ratios.append(log.wall_time_s / floor_s)
        floor_cpu_ratios.append(cpu_s / floor_cpu_s)
        ticks_per_step = log.ticks / log.steps
        cpp.append(cpp_s)
        msea.append(log.wall_time_s)
        msea_cpu.append(cpu_s)
        ratios.append(log.wall_time_s / cpp_s)
    msea_wall_s = statistics.median(msea)
    split = None
    if not args.no_split:
        split = {
            "msea": _split(scenario, duration_s),
            "floor": _split(scenario, duration_s, FloorSystem),
        }
    sensor = built.stack.sensor
    obstacles = built.scene.obstacles
    camera = _camera_figures(sensor, log.wall_time_s)
    print(
        json.dumps(
            {
                "scenario": scenario.name,
                "scenario_file": args.scenario or "arm.yaml",
                "obstacles": len(obstacles),
                "sensor_pairs": len(built.scene.arm.robot_geometry_ids)
                * sum(len(obstacle.geometry_ids) for obstacle in obstacles),
                "sensor_broadphase_distance_m": scenario.scene.sensor_broadphase_distance_m,
                "sim_time_s": duration_s,
                "contact_model": scenario.scene.contact_model,
                "repeats": len(msea),
                "msea_wall_s": msea_wall_s,
                "cpp_wall_s": statistics.median(cpp),
                "ratio_vs_cpp": statistics.median(ratios),
                "floor_wall_s": statistics.median(floor),
                "ratio_vs_python_floor": statistics.median(floor_ratios),
                "cpu_ratio_vs_python_floor": statistics.median(floor_cpu_ratios),
                "realtime_factor": duration_s / msea_wall_s,
                "msea_cpu_s": statistics.median(msea_cpu),
                "cpu_realtime_factor": duration_s / statistics.median(msea_cpu),
                # The host's speed in the same run: the shared cores of this
                # project vary by +-20 % within minutes.
                "cpp_realtime_factor": duration_s / statistics.median(cpp),
                "controller_ticks_per_step": ticks_per_step,
                "split": split,
                "camera": camera,
                "load_average_1min": os.getloadavg()[0],
                # Drake 1.58 (Python >= 3.12) runs the Python systems ~15 %
                # faster than 1.51.1, the newest for Python 3.11 (docs/arm.md).
                "python": platform.python_version(),
                "drake": drake_version(),
                "goals": {
                    "ratio_vs_python_floor": 1.25,
                    "ratio_vs_cpp": 2.0,
                    "realtime_factor": _realtime_goal(camera, obstacles),
                    "controller_ticks_per_step": 1.0,
                },
            }
        )
    )


if __name__ == "__main__":
    main()
