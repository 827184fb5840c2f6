"""The child process that runs a worker's samples (msea_drake.campaign.sample_process)."""

import os

import pytest

from msea_drake.campaign import sample_process
from msea_drake.campaign.sample_process import (
    MAX_RSS_ENV,
    SampleProcess,
    SampleProcessError,
    call_in_sample_process,
    max_rss_bytes_from_env,
    resident_bytes,
)

#: What a leaking call keeps alive in its process, per call [bytes].
LEAK_BYTES = 60_000_000
_KEPT = []


def _leak_and_report(n_bytes: int) -> tuple[int, int]:
    """Keeps ``n_bytes`` alive in this process (as a leaking diagram does); (pid, rss)."""
    block = bytearray(n_bytes)
    block[::4096] = b"x" * len(block[::4096])  # touch every page: resident
    _KEPT.append(block)
    return os.getpid(), resident_bytes()


def _fail(message: str):
    raise ValueError(message)


def _die():
    os._exit(7)


def _print_and_return(value):
    # Printed output must not corrupt the answer on the private pipe.
    print("noise on stdout " * 100)
    os.write(1, b"raw noise on fd 1\n")
    return value


def test_calls_run_in_a_child_and_return_their_values():
    process = SampleProcess(int(4e9))
    try:
        pid, _ = process.call(_leak_and_report, 1000)
        assert pid == process.pid
        assert pid != os.getpid()
        assert process.call(_print_and_return, {"a": [1, 2.5]}) == {"a": [1, 2.5]}
        assert process.starts == 1
    finally:
        process.close()
    assert process.pid is None


def test_a_child_past_its_limit_is_replaced_and_memory_stays_bounded():
    baseline = SampleProcess(int(4e9))
    try:
        _, rss_fresh = baseline.call(_leak_and_report, 1000)
    finally:
        baseline.close()
    # Room for two leaks past a fresh child: the third call's child is new.
    limit = rss_fresh + 2.5 * LEAK_BYTES
    process = SampleProcess(int(limit))
    try:
        seen = [process.call(_leak_and_report, LEAK_BYTES) for _ in range(9)]
    finally:
        process.close()
    pids = [pid for pid, _ in seen]
    rss = [value for _, value in seen]
    assert len(set(pids)) >= 3, pids
    assert process.starts == len(set(pids))
    # What the child reported after the last call is that call's memory.
    assert abs(process.last_rss_bytes - rss[-1]) < 0.5 * LEAK_BYTES
    # No child ever holds more than the limit plus one call's growth.
    assert max(rss) <= limit + 1.5 * LEAK_BYTES, (rss, limit)
    # Without the replacement the ninth call's process would hold 9 leaks.
    assert max(rss) < rss_fresh + 9 * LEAK_BYTES


def test_an_exception_in_the_call_names_its_cause_and_the_child_goes_on():
    process = SampleProcess(int(4e9))
    try:
        with pytest.raises(SampleProcessError, match="ValueError: bad gain 3"):
            process.call(_fail, "bad gain 3")
        pid = process.pid
        assert process.call(_print_and_return, 5) == 5
        assert process.pid == pid
    finally:
        process.close()


def test_a_child_that_dies_is_an_error_and_the_next_call_gets_a_new_one():
    process = SampleProcess(int(4e9))
    try:
        with pytest.raises(SampleProcessError, match=r"died during the call \(exit code 7\)"):
            process.call(_die)
        assert process.pid is None
        assert process.call(_print_and_return, "again") == "again"
        assert process.starts == 2
    finally:
        process.close()


def test_the_limit_comes_from_the_environment(monkeypatch):
    monkeypatch.delenv(MAX_RSS_ENV, raising=False)
    assert max_rss_bytes_from_env() == int(sample_process.DEFAULT_MAX_RSS_GB * 1e9)
    monkeypatch.setenv(MAX_RSS_ENV, "1.5")
    assert max_rss_bytes_from_env() == 1_500_000_000
    for bad in ("-1", "lots", "nan"):
        monkeypatch.setenv(MAX_RSS_ENV, bad)
        with pytest.raises(ValueError, match=f"{MAX_RSS_ENV} = '{bad}' is out of range"):
            max_rss_bytes_from_env()


def test_zero_runs_the_call_in_this_process(monkeypatch):
    monkeypatch.setenv(MAX_RSS_ENV, "0")
    pid, _ = call_in_sample_process(_leak_and_report, 10)
    assert pid == os.getpid()
    monkeypatch.setenv(MAX_RSS_ENV, "3")
    try:
        pid, _ = call_in_sample_process(_leak_and_report, 10)
        assert pid != os.getpid()
    finally:
        sample_process._PROCESS.close()


def test_a_bad_limit_is_refused():
    with pytest.raises(ValueError, match="max_rss_bytes = 0 is out of range: it must be > 0"):
        SampleProcess(0)
