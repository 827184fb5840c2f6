"""Campaign throughput: the same small campaign on 1 and on 2 local Dask workers.

Both LocalClusters (1 and 2 single-threaded worker processes) are started
and warmed up (the scene imported on every worker) first; then the campaign
runs alternately on each, ``--repeats`` times, and the medians of the run
times (submission to last result) give ``speedup_2_vs_1`` (the issue's goal:
>= 1.6 on a 2-core machine). Every run's records must equal a serial,
in-process run of the same samples (``identical``: only ``wall_time_s``, a
measurement, may differ).

``--external`` also starts a separate cluster the way one would across
machines (``dask scheduler`` and two ``dask worker`` processes, see
docs/campaigns.md), runs the campaign through ``--scheduler``-style
addressing and checks that its records equal the serial ones; the processes
it started are stopped at the end.

Where the time goes is reported alongside: the cluster start-up (spawning
the worker processes and importing the scene on them, paid once per
campaign, outside ``run_s``), the tasks' own compute time summed over the
workers (``task_s``; ``utilisation = task_s / (workers run_s)``: near 1 means
the scheduler and the end of the campaign cost nothing, so a low speedup
comes from each task running slower next to the other, i.e. from the
machine), and a calibration before every repeat and at the end: the same pure-Python
loop in 1 and in 2 processes at once (``machine_speedup_2_vs_1``, their
median: what the two cores give while the benchmark runs);
``efficiency = speedup_2_vs_1 / machine_speedup_2_vs_1``; and the same runs
in a plain 2-process ``multiprocessing`` pool, one at a time and two at a
time (``pool_speedup_2_vs_1``: the speed-up of the simulation workload
itself without Dask, the engine's baseline measured in the same run).

Prints one JSON object. The machine may be shared: ``load_average`` is
reported so that a low speedup can be read against it.

    python benchmarks/campaign_speed.py [--samples 8] [--duration 1.5] [--repeats 3]
        [--runs-per-task 1] [--external]
"""

import argparse
import json
import logging
import multiprocessing
import os
import shutil
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

from msea_drake.campaign.engine import records_equal, run_samples, start_local_cluster
from msea_drake.campaign.sampling import draw_samples
from msea_drake.controllers.registry import IC, MSEA, SEA, SSM
from msea_drake.scenes.slider.campaign import DEFAULT_SPREAD, run_sample
from msea_drake.scenes.slider.scenario import Scenario

CONTROLLERS = (IC, SEA, MSEA, SSM)


def _spin(loops: int) -> float:
    """A pure-Python CPU loop; returns its own duration (s)."""
    start = time.perf_counter()
    total = 0
    for value in range(loops):
        total += value * value % 7
    return time.perf_counter() - start


def _plain_run(run) -> float:
    """One (scenario, controller) run in a plain process; returns its duration (s)."""
    scenario, controller = run
    start = time.perf_counter()
    run_sample(scenario, controller)
    return time.perf_counter() - start


def _pool_times(pool, runs) -> tuple[float, float]:
    """The runs one at a time, then two at a time, in a plain 2-process pool (s)."""
    start = time.perf_counter()
    for run in runs:
        pool.apply(_plain_run, (run,))
    one = time.perf_counter() - start
    start = time.perf_counter()
    pool.map(_plain_run, runs, chunksize=1)
    return one, time.perf_counter() - start


def _machine_speedup(loops: int = 6_000_000, repeats: int = 2) -> dict:
    """What two processes get from the machine now, against one (calibration)."""
    context = multiprocessing.get_context("spawn")
    one, two = [], []
    with context.Pool(2) as pool:
        pool.map(_spin, [10_000, 10_000])  # start both processes first
        for _ in range(repeats):
            start = time.perf_counter()
            pool.apply(_spin, (loops,))
            one.append(time.perf_counter() - start)
            start = time.perf_counter()
            pool.map(_spin, [loops, loops], chunksize=1)
            two.append(time.perf_counter() - start)
    # Two loops in parallel against one: 2 x (one loop's time) / (both loops' time).
    return {
        "one_loop_s": round(statistics.median(one), 3),
        "two_loops_in_parallel_s": round(statistics.median(two), 3),
        "machine_speedup_2_vs_1": round(2.0 * statistics.median(one) / statistics.median(two), 3),
    }


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _external_cluster_check(samples, serial_records) -> dict:
    """Runs the campaign on `dask scheduler` + 2 `dask worker` processes started here."""
    from distributed import Client

    dask = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
    if dask is None:
        return {"skipped": "no `dask` command found"}
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    started = []
    try:
        started.append(
            subprocess.Popen(
                [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        for _ in range(2):
            started.append(
                subprocess.Popen(
                    [
                        dask,
                        "worker",
                        address,
                        "--nthreads",
                        "1",
                        "--nworkers",
                        "1",
                        "--no-dashboard",
                    ],
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                    # As docs/campaigns.md advises for hand-started workers.
                    env={**os.environ, "DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False"},
                )
            )
        deadline = time.monotonic() + 120.0
        client = None
        while client is None:
            try:
                client = Client(address, timeout=5)
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        try:
            client.wait_for_workers(2, timeout=120)
            result = run_samples(run_sample, samples, CONTROLLERS, client=client, progress=None)
        finally:
            client.close()
        return {
            "address": address,
            "workers": result.engine["workers"],
            "run_s": round(result.engine["run_s"], 3),
            "identical": records_equal(result.records, serial_records),
        }
    finally:
        for process in reversed(started):  # only the processes started above
            process.terminate()
        for process in started:
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=8)
    parser.add_argument("--duration", type=float, default=1.5)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--runs-per-task", type=int, default=1)
    parser.add_argument("--external", action="store_true")
    args = parser.parse_args()

    from distributed import Client

    logging.getLogger("distributed").setLevel(logging.WARNING)
    base = Scenario().with_values({"duration_s": args.duration})
    samples = draw_samples(base, DEFAULT_SPREAD, args.samples, args.seed)
    serial = run_samples(run_sample, samples, CONTROLLERS, serial=True, progress=None)
    times = {1: [], 2: []}
    utilisation = {1: [], 2: []}
    startup = {}
    identical = True
    clusters = {}
    try:
        for workers in (1, 2):
            start = time.perf_counter()
            cluster = start_local_cluster(workers)
            client = Client(cluster)
            client.wait_for_workers(workers)
            client.run(__import__, run_sample.__module__)
            startup[workers] = time.perf_counter() - start
            clusters[workers] = (cluster, client)
        # Warm-up: a few runs on every worker (first simulations pay one-off costs).
        for _, client in clusters.values():
            run_samples(run_sample, samples[:2], CONTROLLERS, client=client, progress=None)
        calibrations = []
        runs = [(sample.scenario, name) for sample in samples for name in CONTROLLERS]
        pool = multiprocessing.get_context("spawn").Pool(2)
        pool.map(_plain_run, runs[:2], chunksize=1)  # import and warm up both processes
        pool_times = []
        for _ in range(args.repeats):
            calibrations.append(_machine_speedup())
            pool_times.append(_pool_times(pool, runs))
            for workers in (1, 2):
                client = clusters[workers][1]
                result = run_samples(
                    run_sample,
                    samples,
                    CONTROLLERS,
                    client=client,
                    progress=None,
                    runs_per_task=args.runs_per_task,
                )
                times[workers].append(result.engine["run_s"])
                utilisation[workers].append(
                    result.engine["task_s"] / (workers * result.engine["run_s"])
                )
                identical = identical and records_equal(result.records, serial.records)
        calibrations.append(_machine_speedup())
        pool.close()
        pool.join()
    finally:
        for cluster, client in clusters.values():
            client.close()
            cluster.close()
    median_1 = statistics.median(times[1])
    median_2 = statistics.median(times[2])
    machine = statistics.median(item["machine_speedup_2_vs_1"] for item in calibrations)
    report = {
        "samples": args.samples,
        "controllers": list(CONTROLLERS),
        "duration_s": args.duration,
        "repeats": args.repeats,
        "runs_per_task": args.runs_per_task,
        "serial_in_process_s": round(serial.engine["run_s"], 3),
        "startup_s": {str(key): round(value, 3) for key, value in startup.items()},
        "one_worker_s": [round(value, 3) for value in times[1]],
        "two_workers_s": [round(value, 3) for value in times[2]],
        "one_worker_median_s": round(median_1, 3),
        "two_workers_median_s": round(median_2, 3),
        "utilisation_1": round(statistics.median(utilisation[1]), 3),
        "utilisation_2": round(statistics.median(utilisation[2]), 3),
        "speedup_2_vs_1": round(median_1 / median_2, 3),
        # Each 1-worker run against the 2-worker run right after it: less
        # sensitive to a load that drifts over the benchmark.
        "speedup_paired": [
            round(one / two, 3) for one, two in zip(times[1], times[2], strict=True)
        ],
        "speedup_paired_median": round(
            statistics.median(one / two for one, two in zip(times[1], times[2], strict=True)), 3
        ),
        "goal_speedup": 1.6,
        "machine_calibration": calibrations,
        # The same runs in a plain 2-process multiprocessing pool, no Dask:
        # what two processes get on this very workload at this time.
        "pool_one_at_a_time_s": [round(one, 3) for one, _ in pool_times],
        "pool_two_at_a_time_s": [round(two, 3) for _, two in pool_times],
        "pool_speedup_2_vs_1": round(
            statistics.median(one for one, _ in pool_times)
            / statistics.median(two for _, two in pool_times),
            3,
        ),
        "machine_speedup_2_vs_1": round(machine, 3),
        "efficiency": round(median_1 / median_2 / machine, 3),
        "identical": identical,
        "cores": os.cpu_count(),
        "load_average": [round(value, 2) for value in os.getloadavg()],
    }
    if args.external:
        report["external_cluster"] = _external_cluster_check(samples, serial.records)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
