"""Campaigns on a real cluster (``dask scheduler`` + two ``dask worker``) that fail.

Every process is started on 127.0.0.1 by the test and stopped by it.
"""

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from msea_drake.campaign.engine import records_equal, run_samples
from msea_drake.campaign.sampling import draw_samples
from msea_drake.core.spread import Spread, Uniform
from msea_drake.scenes.slider.scenario import Scenario

TESTS = Path(__file__).resolve().parent
DASK = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
MSEA_DRAKE = str(Path(sys.executable).parent / "msea-drake")

pytestmark = pytest.mark.skipif(DASK is None, reason="no `dask` command")


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class Cluster:
    """A scheduler and two single-threaded workers without nannies (a kill is final)."""

    def __init__(self, log: Path):
        self.address = f"tcp://127.0.0.1:{_free_port()}"
        env = {
            **os.environ,
            "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]),
            "CAMPAIGN_RUN_LOG": str(log),
            "DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False",
        }
        quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": env}
        port = self.address.rsplit(":", 1)[1]
        self.scheduler = subprocess.Popen(
            [DASK, "scheduler", "--host", "127.0.0.1", "--port", port, "--no-dashboard"], **quiet
        )
        worker = [DASK, "worker", self.address, "--nthreads", "1", "--no-nanny"]
        worker += ["--no-dashboard", "--host", "127.0.0.1"]
        self.workers = [subprocess.Popen(worker, **quiet) for _ in range(2)]

    def client(self):
        from distributed import Client

        deadline = time.monotonic() + 60.0
        while True:
            try:
                client = Client(self.address, timeout=5)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.3)
        client.wait_for_workers(2, timeout=60)
        return client

    def stop(self):
        processes = [*self.workers, self.scheduler]
        for process in processes:
            if process.poll() is None:
                process.terminate()
        for process in processes:
            try:
                process.wait(timeout=3)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


@pytest.fixture
def cluster(tmp_path):
    started = Cluster(tmp_path / "runs.log")
    yield started
    started.stop()


def _wait_for_lines(path: Path, count: int, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not (path.exists() and len(path.read_text().splitlines()) >= count):
        assert time.monotonic() < deadline, f"{path}: fewer than {count} lines"
        time.sleep(0.05)


def test_a_killed_worker_loses_nothing_that_had_finished(cluster, tmp_path):
    import campaign_stand_in

    samples = draw_samples(Scenario(), Spread({"msea.safe_energy_J": Uniform(0.5, 1.5)}), 12, 5)
    controllers = ("IC", "MSEA")
    serial = run_samples(
        campaign_stand_in.run_sample, samples, controllers, serial=True, progress=None
    )
    client = cluster.client()
    log = tmp_path / "runs.log"
    try:
        import threading

        def kill_one_worker():
            _wait_for_lines(log, 12)  # half of the 24 runs are done
            cluster.workers[0].send_signal(signal.SIGKILL)

        killer = threading.Thread(target=kill_one_worker)
        killer.start()
        result = run_samples(
            campaign_stand_in.run_sample, samples, controllers, client=client, progress=None
        )
        killer.join()
    finally:
        client.close()
    assert cluster.workers[0].poll() == -signal.SIGKILL
    assert result.completed == list(range(12)) and not result.interrupted
    assert records_equal(result.records, serial.records)
    # Only the run the killed worker had in hand is computed twice: the
    # results it had finished were already taken (before: recomputed).
    runs = log.read_text().splitlines()
    assert len(set(runs)) == 24
    assert len(runs) - 24 <= 2, f"{len(runs) - 24} runs computed again"


def _campaign(out: Path, *engine: str) -> subprocess.Popen:
    argv = [MSEA_DRAKE, "campaign", "--samples", "6", "--seed", "2", "--duration", "0.3"]
    argv += ["--controllers", "IC", "--out", str(out), *engine]
    # The client gives a lost scheduler this long to come back (default 30 s).
    env = {**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "5s"}
    return subprocess.Popen(
        argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )


def _read_results(out: Path):
    frame = pd.read_parquet(out / "results.parquet").drop(columns="wall_time_s")
    frame["reproduce"] = frame["reproduce"].str.replace(str(out), "OUT", regex=False)
    return frame


def _after_samples(process: subprocess.Popen, done: int) -> list:
    """Reads the progress lines on stderr until ``done`` samples are finished."""
    lines = []
    for line in process.stderr:
        lines.append(line)
        if f" {done}/6 samples" in line:
            return lines
    raise AssertionError(f"the campaign ended before {done} samples: {''.join(lines)}")


@pytest.mark.slow
def test_the_cli_survives_a_killed_worker_and_a_lost_scheduler_stops_in_one_line(cluster, tmp_path):
    serial = _campaign(tmp_path / "serial", "--serial")
    assert serial.wait(timeout=300) == 0, serial.stderr.read()
    expected = _read_results(tmp_path / "serial")
    cluster.client().close()  # the workers are up

    # A worker SIGKILLed mid-run: exit 0, the serial results.
    killed = _campaign(tmp_path / "killed", "--scheduler", cluster.address)
    _after_samples(killed, 2)
    cluster.workers[1].send_signal(signal.SIGKILL)
    assert killed.wait(timeout=300) == 0, killed.stderr.read()
    pd.testing.assert_frame_equal(_read_results(tmp_path / "killed"), expected)

    # The scheduler lost mid-run: one line, no traceback; --resume completes.
    out = tmp_path / "lost"
    lost = _campaign(out, "--scheduler", cluster.address)
    _after_samples(lost, 2)
    cluster.scheduler.send_signal(signal.SIGKILL)
    assert lost.wait(timeout=120) == 1
    err = lost.stderr.read()
    # One line besides the progress bar: no traceback, no Dask log lines.
    lines = [line for line in err.splitlines() if not line.startswith("campaign [")]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("msea-drake campaign: stopped (lost the scheduler) after 2/6")
    resumed = _campaign(out, "--serial", "--resume")
    assert resumed.wait(timeout=300) == 0, resumed.stderr.read()
    pd.testing.assert_frame_equal(_read_results(out), expected)
