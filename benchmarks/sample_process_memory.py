"""Memory of a process that runs arm samples one after the other, with and without recycling.

A Diagram holding a Python ``LeafSystem`` is never freed with drake 1.51.1
(docs/campaigns.md, "Where the memory goes"), so a Dask worker that runs
sample after sample grows. The campaign's tasks therefore run their samples
in a :class:`msea_drake.campaign.sample_process.SampleProcess`, replaced
once its resident memory passes a limit.

This runs the same arm samples (``--scenario``, default the whole-body
person's ``arm_whole_body.yaml``; seeds 0..N-1, ``--duration`` simulated
seconds, MSEA) through two sample processes that differ only in
that limit, alternately (sample i on the first, then on the second, so both
see the machine's load alike):

- ``kept``: a limit no run reaches, i.e. one process for all samples (what a
  worker did before);
- ``recycled``: ``--limit-gb``, the child replaced past it.

Printed as one JSON object: per mode the child's resident memory after each
sample (GB), its largest, the children started, the wall time per sample
(median, s); ``kept``'s growth per sample (MB, the least-squares slope over
the samples after the first); and ``identical``: the metrics of every sample
are equal in both modes (only ``wall_time_s``, a measurement, may differ).

    python benchmarks/sample_process_memory.py [--samples 12] [--duration 2.0] [--limit-gb 0.8]
        [--scenario arm_whole_body.yaml]
"""

import argparse
import json
import os
import statistics
import time

import numpy as np

from msea_drake.campaign.engine import records_equal
from msea_drake.campaign.sample_process import SampleProcess


def _run_arm_sample(scenario_name: str, seed: int, duration_s: float) -> dict:
    # Imported in the child: the parent stays free of pydrake.
    from msea_drake.scenes.arm.campaign import run_sample
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    scenario = load_arm_scenario(scenario_name).with_values(
        {"seed": seed, "duration_s": duration_s}
    )
    return run_sample(scenario, "MSEA")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=12)
    parser.add_argument("--duration", type=float, default=2.0, help="simulated s per sample")
    parser.add_argument("--scenario", default="arm_whole_body.yaml", help="an arm scenario")
    parser.add_argument("--limit-gb", type=float, default=0.8, help="the recycled mode's limit")
    args = parser.parse_args()

    modes = {
        "kept": SampleProcess(int(1e12)),
        "recycled": SampleProcess(int(args.limit_gb * 1e9)),
    }
    rss = {name: [] for name in modes}
    wall = {name: [] for name in modes}
    results = {name: [] for name in modes}
    try:
        for seed in range(args.samples):
            for name, process in modes.items():
                start = time.perf_counter()
                metrics = process.call(_run_arm_sample, args.scenario, seed, args.duration)
                wall[name].append(time.perf_counter() - start)
                rss[name].append(process.last_rss_bytes / 1e9)
                results[name].append(metrics)
    finally:
        for process in modes.values():
            process.close()

    kept = np.asarray(rss["kept"])
    growth_mb = (
        float(np.polyfit(np.arange(1, len(kept)), kept[1:], 1)[0] * 1e3) if len(kept) > 2 else None
    )
    report = {
        "scenario": args.scenario,
        "samples": args.samples,
        "duration_s": args.duration,
        "limit_gb": args.limit_gb,
        "load_average": os.getloadavg(),
        "kept_growth_per_sample_MB": growth_mb,
        "identical": records_equal(results["kept"], results["recycled"]),
    }
    for name, process in modes.items():
        report[name] = {
            "rss_after_each_GB": [round(value, 3) for value in rss[name]],
            "max_rss_GB": round(max(rss[name]), 3),
            "children_started": process.starts,
            "median_wall_per_sample_s": round(statistics.median(wall[name]), 3),
            "total_wall_s": round(sum(wall[name]), 2),
        }
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
