"""Wall time of the 4 pi s paper scenario: the Python MSEA stack vs a matched C++ baseline.

The baseline (``build_cpp_reference_diagram``) is the same diagram: the same
scene (plant, obstacle path sources, reference), the same range sensor with
its random sources and the same eight loggers at the same rates; only the three
msea systems (PerceptionEstimator, StageFsm, TankImpedanceController) are
replaced by Drake's C++ PidController with k_0, b_0 (= the IC law, eq. 4) and
constant sources standing in for their logged outputs. The two are run
interleaved, so machine load affects both alike.

Prints one JSON line: ``ratio_vs_cpp`` (median over ``--repeats`` of MSEA wall
time / baseline wall time of the same round), ``realtime_factor`` (simulated /
median MSEA wall time), ``controller_ticks_per_step`` (the law's evaluations
per plant step in one MSEA run), the medians, and the goals.
"""

import argparse
import json
import statistics
import time

from pydrake.systems.analysis import Simulator

from msea_drake.diagrams.one_dof import (
    build_cpp_reference_diagram,
    build_one_dof_diagram,
    simulate,
)
from msea_drake.scenario import load_scenario


def _cpp_wall_s(scenario) -> float:
    diagram, scene = build_cpp_reference_diagram(scenario)
    simulator = Simulator(diagram)
    scene.set_initial_state(simulator.get_mutable_context())
    start = time.perf_counter()
    simulator.AdvanceTo(scenario.duration_s)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="interleaved rounds (>= 5)")
    args = parser.parse_args()
    scenario = load_scenario()
    msea, cpp, ratios = [], [], []
    ticks_per_step = None
    for _ in range(max(args.repeats, 1)):
        built = build_one_dof_diagram(scenario, "MSEA")
        cpp_s = _cpp_wall_s(scenario)
        msea_s = simulate(built).wall_time_s
        steps = round(scenario.duration_s / scenario.robot.control_period_s)
        ticks_per_step = built.controller.num_ticks_computed / steps
        cpp.append(cpp_s)
        msea.append(msea_s)
        ratios.append(msea_s / cpp_s)
    msea_wall_s = statistics.median(msea)
    print(
        json.dumps(
            {
                "sim_time_s": scenario.duration_s,
                "repeats": len(msea),
                "msea_wall_s": msea_wall_s,
                "cpp_wall_s": statistics.median(cpp),
                "ratio_vs_cpp": statistics.median(ratios),
                "realtime_factor": scenario.duration_s / msea_wall_s,
                "controller_ticks_per_step": ticks_per_step,
                "goals": {
                    "ratio_vs_cpp": 1.4,
                    "realtime_factor": 10.0,
                    "controller_ticks_per_step": 1.0,
                },
            }
        )
    )


if __name__ == "__main__":
    main()
