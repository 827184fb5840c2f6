"""Runs campaign samples serially or on a Dask cluster and collects flat records.

The unit of work is a *run*: one controller on one sample's scenario,
simulated by the scene's ``run_sample``, giving one flat record (metrics and
invariant violations, never logs). On Dask a task holds ``runs_per_task``
consecutive runs (default 1: one run, about 0.3-0.7 s of simulation on the
slider, against a few ms of scheduling, so finer tasks only balance the two
workers better at the end of a campaign; raise it for scenes whose runs take
milliseconds). Once every run of a sample is in, the cross-run checks (MSEA
against IC) are added in this process. A run that raises is recorded with
its traceback in ``error`` and the other runs go on; a task lost as a whole
(a worker died) gives an error record for each of its runs.

Engines:

- ``serial``: in this process, one sample after the other (no Dask);
- a ``LocalCluster`` of W single-threaded worker processes (``workers=W``);
- an existing cluster at ``scheduler="tcp://host:port"``, started elsewhere
  with ``dask scheduler`` and ``dask worker`` (see ``docs/campaigns.md``).

Every sample carries its own seed (see ``sampling``), so the records are
identical whatever the engine, the worker count and the completion order
(records are sorted by sample and controller); only ``wall_time_s``, a
measurement, differs. Ctrl-C (KeyboardInterrupt, or :class:`Stop` raised by a
signal handler, e.g. for SIGTERM) or a lost scheduler stops submitting,
cancels what is pending and returns what is done, marked ``interrupted``
with the reason in ``stopped``.

Results are gathered as they complete (``distributed.as_completed``): each
finished task's records are taken into this process and its future released
at once, so a worker that dies later loses nothing that had finished (the
scheduler would otherwise recompute every result it held). ``on_sample``
sees each sample as soon as all its runs are in (the campaign writes it to
disk there, ``msea_drake.campaign.store``).
"""

import dataclasses
import importlib
import json
import logging
import math
import os
import signal
import sys
import threading
import time
import traceback

from msea_drake.campaign.sample_process import call_in_sample_process
from msea_drake.controllers.registry import IC, MSEA
from msea_drake.run_records import check_pair_violations


def flatten_metrics(metrics: dict) -> dict:
    """The scalar metrics of a summary.json controller entry, as flat columns.

    Scalars (numbers, bools, strings, None) are kept under their name; a dict
    of scalars becomes ``name_key`` columns (``stage_time_s_I``); a list
    gives ``name_count`` (``contact_intervals_s_count``, the number of
    contacts) and is otherwise dropped. Non-finite floats become None.
    """
    flat = {}
    for name, value in metrics.items():
        if isinstance(value, dict):
            for key, item in value.items():
                if _is_scalar(item):
                    flat[f"{name}_{key}"] = _clean(item)
        elif isinstance(value, list | tuple):
            flat[f"{name}_count"] = len(value)
        elif _is_scalar(value):
            flat[name] = _clean(value)
    return flat


def _is_scalar(value) -> bool:
    return value is None or isinstance(value, bool | int | float | str)


def _clean(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _error_text() -> str:
    return traceback.format_exc(limit=8)


class Stop(KeyboardInterrupt):
    """Raised (by a signal handler) to stop a campaign like Ctrl-C does.

    Args:
        reason: what stopped it, e.g. "SIGTERM"; it becomes
            ``EngineResult.stopped``.
    """

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


#: ``EngineResult.stopped`` after Ctrl-C.
CTRL_C = "Ctrl-C"
#: ``EngineResult.stopped`` when the connection to the scheduler was lost.
LOST_SCHEDULER = "lost the scheduler"


def _stop_reason(interrupt: KeyboardInterrupt) -> str:
    return getattr(interrupt, "reason", CTRL_C)


def error_message(text: str | None) -> str | None:
    """The one line of an error text that names what failed.

    For a traceback: the exception's type and the first line of its message
    (Drake's multi-line errors put the cause there and end with a matrix
    such as ``[inf  inf  inf]``, which names nothing); of chained
    exceptions, the last. Other texts: their first non-empty line.
    """
    if text is None:
        return None
    lines = [line.rstrip() for line in str(text).strip().splitlines()]
    starts = [i for i, line in enumerate(lines) if line.startswith("Traceback (most recent call")]
    body = lines[starts[-1] + 1 :] if starts else lines
    candidates = [line for line in body if line and not line[0].isspace()]
    if not candidates:
        candidates = [line.strip() for line in body if line.strip()] or [""]
    first = candidates[0]
    if first.endswith(":"):  # "RuntimeError:" with its message on the next lines
        rest = [line.strip() for line in body[body.index(first) + 1 :] if line.strip()]
        if rest:
            first = f"{first} {rest[0]}"
    return first


def run_one(run_sample, index: int, scenario, controller: str) -> dict:
    """Simulates one controller on one sample: its flat record.

    Args:
        run_sample: the scene's ``run_sample(scenario, controller_name)``.
        index: the sample index (copied into the record).
        scenario: the sample's validated Scenario.
        controller: the controller name.

    Returns:
        ``sample``, ``controller``, ``error`` (None or a traceback),
        ``violations`` (list of dicts) and the flattened metrics.
    """
    record = {"sample": int(index), "controller": controller, "error": None, "violations": []}
    try:
        metrics = dict(run_sample(scenario, controller))
        record["violations"] = list(metrics.pop("violations", None) or [])
        record.update(flatten_metrics(metrics))
    except Exception:
        record["error"] = _error_text()
    return record


def run_runs_task(run_sample, runs) -> tuple[list[dict], float]:
    """The Dask task: several runs, one after the other.

    Args:
        run_sample: the scene's ``run_sample``.
        runs: ``(index, scenario, controller)`` triples.

    Returns:
        (their records, the task's own compute time in s). The time is kept
        out of the records, so they stay identical whatever the engine.
    """
    start = time.perf_counter()
    records = [run_one(run_sample, *run) for run in runs]
    return records, time.perf_counter() - start


def add_pair_violations(records: list[dict]) -> list[dict]:
    """Adds the MSEA-against-IC checks to the MSEA record of one sample's records."""
    by_name = {record["controller"]: record for record in records if record["error"] is None}
    if MSEA in by_name and IC in by_name:
        by_name[MSEA]["violations"].extend(check_pair_violations(by_name[MSEA], by_name[IC]))
    return records


def run_sample_task(run_sample, index: int, scenario, controllers: tuple) -> list[dict]:
    """Simulates every controller of one sample (the serial engine's step).

    Args:
        run_sample: the scene's ``run_sample(scenario, controller_name)``.
        index: the sample index (copied into the records).
        scenario: the sample's validated Scenario.
        controllers: controller names.

    Returns:
        One record per controller (see :func:`run_one`), with the MSEA
        record's cross-run violations.
    """
    return add_pair_violations([run_one(run_sample, index, scenario, name) for name in controllers])


def _failed_records(runs, error: str) -> list[dict]:
    return [
        {"sample": int(index), "controller": name, "error": error, "violations": []}
        for index, _, name in runs
    ]


class ProgressBar:
    """A one-line progress bar with ETA on a terminal stream.

    Args:
        total: number of samples.
        stream: where to draw (default stderr); nothing is drawn if None.
        width: bar width in characters.
    """

    def __init__(self, total: int, stream=sys.stderr, width: int = 30):
        self.total = total
        self.stream = stream
        self.width = width
        self.start = time.perf_counter()
        self._last_draw = -math.inf
        self._last_decile = 0
        self._open_line = False
        self._tty = bool(stream is not None and getattr(stream, "isatty", lambda: False)())

    def update(self, done: int, errors: int, *, force: bool = False) -> None:
        """Redraws (at most 5 times a second on a terminal, every 10 % otherwise)."""
        if self.stream is None or self.total == 0:
            return
        now = time.perf_counter()
        decile = 10 * done // self.total
        if not force and done < self.total:
            if self._tty and now - self._last_draw < 0.2:
                return
            if not self._tty and decile <= self._last_decile:
                return
        self._last_draw = now
        self._last_decile = decile
        elapsed = now - self.start
        fraction = done / self.total
        eta = elapsed / done * (self.total - done) if done else math.nan
        filled = round(self.width * fraction)
        bar = "#" * filled + "." * (self.width - filled)
        line = (
            f"campaign [{bar}] {done}/{self.total} samples {fraction:4.0%}  "
            f"elapsed {_clock(elapsed)}  ETA {_clock(eta)}  errors {errors}"
        )
        if self._tty:
            self.stream.write("\r" + line)
            self._open_line = True
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        """Ends the bar's line."""
        if self._open_line:
            self.stream.write("\n")
            self.stream.flush()
            self._open_line = False


def _clock(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "--:--"
    seconds = round(seconds)
    hours, rest = divmod(seconds, 3600)
    minutes, seconds = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{seconds:02d}" if hours else f"{minutes:02d}:{seconds:02d}"


@dataclasses.dataclass
class EngineResult:
    """What ``run_samples`` returns.

    Attributes:
        records: flat records (see ``run_sample_task``), sorted by sample and
            controller order; only completed samples.
        completed: indices of the completed samples.
        interrupted: True if the campaign was stopped early.
        engine: ``{"kind": "serial"|"local"|"scheduler"|"client", "workers":
            n, "address": ..., "startup_s": ..., "run_s": ...}``; on Dask also
            ``task_s`` (the tasks' own compute time, summed: ``task_s /
            (workers run_s)`` is the workers' utilisation), ``tasks`` and
            ``runs_per_task``.
        stopped: why it stopped early (``CTRL_C``, ``LOST_SCHEDULER``, a
            ``Stop`` reason such as "SIGTERM"), None if it was not.
    """

    records: list
    completed: list
    interrupted: bool
    engine: dict
    stopped: str | None = None


def default_workers() -> int:
    """The number of cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


#: Dask configuration of the campaign's local workers: no statistical
#: profiler (it samples every worker thread's stack every 10 ms, which takes
#: the GIL from the simulation; nobody reads the profiles of a campaign).
#: For ``dask worker`` processes started by hand the same setting is the
#: environment variable ``DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False``.
WORKER_CONFIG = {"distributed.worker.profile.enabled": False}


def start_local_cluster(workers: int):
    """A LocalCluster of ``workers`` single-threaded worker processes (no dashboard).

    The worker processes ignore SIGINT: a Ctrl-C on the terminal reaches the
    whole process group, and only this process should handle it (keep the
    results, then close the cluster, which stops the workers). They run with
    ``WORKER_CONFIG``.
    """
    import dask
    from distributed import LocalCluster

    previous = None
    if threading.current_thread() is threading.main_thread():
        # A child inherits an ignored signal across exec; Python then keeps
        # it ignored instead of raising KeyboardInterrupt.
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        # Each Nanny copies the configuration in force when it is created.
        with dask.config.set(WORKER_CONFIG):
            return LocalCluster(
                n_workers=int(workers),
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)


def run_samples(
    run_sample,
    samples,
    controllers: tuple,
    *,
    serial: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    progress=sys.stderr,
    runs_per_task: int = 1,
    on_sample=None,
) -> EngineResult:
    """Runs every sample and returns the records.

    Args:
        run_sample: the scene's ``run_sample`` (a module-level function).
        samples: ``sampling.Sample`` objects.
        controllers: controller names.
        serial: run in this process without Dask.
        workers: size of the LocalCluster to start (default: the core count).
        scheduler: address of a running Dask scheduler (instead of a
            LocalCluster).
        client: an existing ``distributed.Client`` to use (tests, benchmarks);
            it is not closed.
        progress: stream for the progress bar, or None.
        runs_per_task: runs (sample, controller) per Dask task, >= 1. The
            records do not depend on it.
        on_sample: ``on_sample(index, records)``, called in this process as
            soon as every run of a sample is in (in completion order).

    Returns:
        The records of the completed samples (a sample is completed when all
        its runs are).
    """
    if not (isinstance(runs_per_task, int) and runs_per_task >= 1):
        raise ValueError(f"runs_per_task = {runs_per_task!r} is out of range: it must be >= 1")
    samples = list(samples)
    controllers = tuple(controllers)
    order = {name: position for position, name in enumerate(controllers)}
    bar = ProgressBar(len(samples), progress)
    done: dict[int, list] = {}
    errors = 0
    stopped = None
    start = time.perf_counter()
    engine = {"kind": "serial", "workers": 1, "address": None, "startup_s": 0.0}

    def collect(index, records):
        nonlocal errors
        done[index] = records
        errors += sum(record["error"] is not None for record in records)
        if on_sample is not None:
            on_sample(index, records)
        bar.update(len(done), errors)

    if serial:
        run_start = time.perf_counter()
        try:
            for sample in samples:
                collect(
                    sample.index,
                    run_sample_task(run_sample, sample.index, sample.scenario, controllers),
                )
        except KeyboardInterrupt as interrupt:
            stopped = _stop_reason(interrupt)
        engine["run_s"] = time.perf_counter() - run_start
    else:
        from concurrent.futures import CancelledError

        from distributed import Client, as_completed

        cluster = None
        own_client = client is None
        try:
            if client is None:
                if scheduler is not None:
                    client = Client(scheduler)
                    engine.update(kind="scheduler", address=scheduler)
                else:
                    workers = default_workers() if workers is None else int(workers)
                    cluster = start_local_cluster(workers)
                    client = Client(cluster)
                    engine.update(kind="local")
                client.wait_for_workers(1, timeout=120)
            else:
                engine.update(kind="client", address=client.scheduler.address)
            # Import the scene on every worker now: a cluster without
            # msea_drake fails here, loudly, instead of in every task.
            for attempt in range(3):
                try:
                    client.run(importlib.import_module, run_sample.__module__)
                    break
                except OSError:  # a worker died during the broadcast
                    if attempt == 2:
                        raise
                    time.sleep(1.0)
            engine["workers"] = len(client.scheduler_info(n_workers=-1)["workers"])
            engine["address"] = engine["address"] or client.scheduler.address
            engine["startup_s"] = time.perf_counter() - start
            run_start = time.perf_counter()
            runs = [
                (sample.index, sample.scenario, name) for sample in samples for name in controllers
            ]
            chunks = [
                runs[start : start + runs_per_task] for start in range(0, len(runs), runs_per_task)
            ]
            pending = {sample.index: len(controllers) for sample in samples}
            partial: dict[int, list] = {sample.index: [] for sample in samples}
            chunk_of = {}
            task_s = 0.0
            completed = as_completed()
            try:
                for chunk in chunks:
                    future = client.submit(
                        call_in_sample_process, run_runs_task, run_sample, chunk, pure=False
                    )
                    chunk_of[future.key] = chunk
                    completed.add(future)
                del future  # as_completed and chunk_of hold what is pending
                for future in completed:
                    chunk = chunk_of.pop(future.key)
                    try:
                        records, seconds = future.result()
                        task_s += seconds
                    except CancelledError:
                        # Nobody cancels a campaign's tasks but the client
                        # itself, when its connection to the scheduler is lost.
                        stopped = LOST_SCHEDULER
                        break
                    except Exception as error:
                        records = _failed_records(
                            chunk, f"task failed: {type(error).__name__}: {error}"
                        )
                    # The result is here: let the scheduler forget it, so a
                    # worker lost later does not make it recompute this task.
                    future.release()
                    del future
                    for record in records:
                        index = record["sample"]
                        partial[index].append(record)
                        pending[index] -= 1
                        if pending[index] == 0:
                            collect(index, add_pair_violations(partial.pop(index)))
            except KeyboardInterrupt as interrupt:
                stopped = _stop_reason(interrupt)
            if stopped is not None:
                _quietly(lambda: client.cancel(list(completed.futures)))
            engine["task_s"] = task_s
            engine["tasks"] = len(chunks)
            engine["runs_per_task"] = runs_per_task
            engine["run_s"] = time.perf_counter() - run_start
        finally:
            if own_client and client is not None:
                _quietly(client.close)
            if cluster is not None:
                _quietly(cluster.close)
    bar.close()
    records = [
        record
        for index in sorted(done)
        for record in sorted(done[index], key=lambda record: order[record["controller"]])
    ]
    return EngineResult(records, sorted(done), stopped is not None, engine, stopped)


def _quietly(close) -> None:
    try:
        close()
    except Exception:  # closing after Ctrl-C may race with dying workers
        pass


def records_equal(a: list, b: list, *, ignore=("wall_time_s",)) -> bool:
    """True if two record lists agree exactly except for the ``ignore`` columns."""

    def strip(records):
        return [
            json.dumps({k: v for k, v in record.items() if k not in ignore}, sort_keys=True)
            for record in records
        ]

    return strip(a) == strip(b)
