"""Wall time of the 4 pi s paper scenario: the Python MSEA stack vs a matched C++ baseline.

The baseline (``build_cpp_reference_diagram``) is the same diagram: the same
scene (plant, obstacle path sources, reference), the same range sensor with
its random sources and the same eight loggers at the same rates; only the three
msea systems (PerceptionEstimator, StageFsm, TankImpedanceController) are
replaced by Drake's C++ PidController with k_0, b_0 (= the IC law, eq. 4) and
constant sources standing in for their logged outputs. A second baseline is
the Python floor (``msea_drake.diagrams.floor.FloorSystem``): the same diagram
with the three systems replaced by do-nothing Python LeafSystems of the same
ports, state sizes, rates and feedthrough, so it differs only in the work our
systems do (C++ systems cannot be built from the pip wheel). The three are run
interleaved, so machine load affects them alike.

Prints one JSON line: ``ratio_vs_cpp`` and ``ratio_vs_python_floor`` (medians
over ``--repeats`` of MSEA wall time / baseline wall time of the same round),
``realtime_factor`` (simulated / median MSEA wall time),
``controller_ticks_per_step`` (the law's evaluations per plant step in one
MSEA run), the medians, and the goals. ``split`` says where a control tick's
CPU time goes, from one more instrumented run of each diagram
(``callback_split``): per Python system, each callback's calls per tick and
its exclusive microseconds, the time its input ports take to evaluate
(``input:<port>``: upstream work, C++ systems included), and the rest (the
plant, SceneGraph, the C++ systems, the Simulator); ``--no-split`` skips it. On a machine
shared with other jobs the wall times mostly measure the wait for a core:
``cpu_ratio_vs_cpp`` and ``cpu_realtime_factor`` are the same figures from the
process CPU time, and ``load_average_1min`` says how busy the machine was.
"""

import argparse
import json
import os
import statistics
import time

from callback_split import instrumented, split_per_tick, timed_advance
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator

from msea_drake.controllers.registry import MSEA
from msea_drake.diagrams.floor import FloorSystem
from msea_drake.scenes.slider.diagram import build_cpp_reference_diagram, build_slider_diagram
from msea_drake.scenes.slider.scenario import load_scenario


def _timed_run(diagram, scene, scenario, seed=None) -> tuple[float, float]:
    """(wall, CPU) seconds of one AdvanceTo over the scenario's duration."""
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    if seed is not None:
        diagram.SetRandomContext(context, RandomGenerator(int(seed)))
    scene.set_initial_state(context)
    wall, cpu = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(scenario.duration_s)
    return time.perf_counter() - wall, time.process_time() - cpu


def _split(scenario, wrap_system=None) -> dict:
    """The per-system table (``callback_split``) of one instrumented run."""
    with instrumented() as split:
        built = build_slider_diagram(scenario, MSEA, wrap_system=wrap_system)
        simulator = Simulator(built.diagram)
        context = simulator.get_mutable_context()
        built.diagram.SetRandomContext(context, RandomGenerator(int(scenario.seed)))
        built.scene.set_initial_state(context)
        simulator.Initialize()
        split.reset()
        cpu_s = timed_advance(simulator, scenario.duration_s)
    steps = round(scenario.duration_s / scenario.robot.control_period_s)
    return split_per_tick(split, steps, cpu_s)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="interleaved rounds (>= 5)")
    parser.add_argument(
        "--no-split", action="store_true", help="skip the per-system split (two more runs)"
    )
    args = parser.parse_args()
    scenario = load_scenario()
    steps = round(scenario.duration_s / scenario.robot.control_period_s)
    load_at_start = os.getloadavg()[0]
    rounds = []
    ticks_per_step = None
    for _ in range(max(args.repeats, 1)):
        built = build_slider_diagram(scenario, MSEA)
        floor = build_slider_diagram(scenario, MSEA, wrap_system=FloorSystem)
        cpp_wall_s, cpp_cpu_s = _timed_run(*build_cpp_reference_diagram(scenario), scenario)
        floor_wall_s, floor_cpu_s = _timed_run(
            floor.diagram, floor.scene, scenario, seed=scenario.seed
        )
        msea_wall_s, msea_cpu_s = _timed_run(
            built.diagram, built.scene, scenario, seed=scenario.seed
        )
        ticks_per_step = built.controller.num_ticks_computed / steps
        rounds.append((msea_wall_s, cpp_wall_s, msea_cpu_s, cpp_cpu_s, floor_wall_s, floor_cpu_s))
    msea_wall, cpp_wall, msea_cpu, cpp_cpu, floor_wall, floor_cpu = (
        statistics.median(column) for column in zip(*rounds, strict=True)
    )
    split = None
    if not args.no_split:
        split = {"msea": _split(scenario), "floor": _split(scenario, FloorSystem)}
    print(
        json.dumps(
            {
                "sim_time_s": scenario.duration_s,
                "repeats": len(rounds),
                "msea_wall_s": msea_wall,
                "cpp_wall_s": cpp_wall,
                "ratio_vs_cpp": statistics.median(r[0] / r[1] for r in rounds),
                "floor_wall_s": floor_wall,
                "ratio_vs_python_floor": statistics.median(r[0] / r[4] for r in rounds),
                "floor_cpu_s": floor_cpu,
                "cpu_ratio_vs_python_floor": statistics.median(r[2] / r[5] for r in rounds),
                "realtime_factor": scenario.duration_s / msea_wall,
                "msea_cpu_s": msea_cpu,
                "cpp_cpu_s": cpp_cpu,
                "cpu_ratio_vs_cpp": statistics.median(r[2] / r[3] for r in rounds),
                "cpu_realtime_factor": scenario.duration_s / msea_cpu,
                "controller_ticks_per_step": ticks_per_step,
                "load_average_1min": os.getloadavg()[0],
                "load_average_1min_at_start": load_at_start,
                "split": split,
                "goals": {
                    "ratio_vs_python_floor": 1.15,
                    "ratio_vs_cpp": 1.4,
                    "realtime_factor": 10.0,
                    "controller_ticks_per_step": 1.0,
                },
            }
        )
    )


if __name__ == "__main__":
    main()
