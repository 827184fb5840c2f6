"""Wall time of the 4 pi s paper scenario: Python MSEA stack vs Drake's C++ PID.

Both diagrams have the same plant (1 ms discrete, point contact), the same
obstacle path and reference, and log the plant signals at 1 ms. The MSEA
diagram adds the range sensor, PerceptionEstimator, StageFsm and the Python
TankImpedanceController (and its own loggers); the baseline replaces all of
that by a C++ PidController with k_0, b_0 (= the IC law, eq. 4).

Prints one JSON object: msea_wall_s and cpp_wall_s (best of ``--repeats``),
ratio_vs_cpp and realtime_factor (simulated / wall time of the MSEA run),
measured in this one run.
"""

import argparse
import json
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
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    scenario = load_scenario()
    msea = []
    cpp = []
    ic = []
    built_msea = build_one_dof_diagram(scenario, "MSEA")
    built_ic = build_one_dof_diagram(scenario, "IC")
    for _ in range(args.repeats):
        # Interleaved, so that machine load affects both alike.
        cpp.append(_cpp_wall_s(scenario))
        msea.append(simulate(built_msea).wall_time_s)
        ic.append(simulate(built_ic).wall_time_s)
    msea_wall_s, cpp_wall_s = min(msea), min(cpp)
    print(
        json.dumps(
            {
                "sim_time_s": scenario.duration_s,
                "repeats": args.repeats,
                "msea_wall_s": msea_wall_s,
                "cpp_wall_s": cpp_wall_s,
                "python_ic_wall_s": min(ic),
                "ratio_vs_cpp": msea_wall_s / cpp_wall_s,
                "realtime_factor": scenario.duration_s / msea_wall_s,
                "targets": {"ratio_vs_cpp": 1.25, "realtime_factor": 10.0},
            }
        )
    )


if __name__ == "__main__":
    main()
