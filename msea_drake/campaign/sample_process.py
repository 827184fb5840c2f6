"""Runs a worker's samples in a child process that is replaced when it grows.

Why: with drake 1.51.1 a Diagram that holds a Python ``LeafSystem`` is never
freed (drake issues #22515, #23930, #24162: the C++ side keeps the Python
system's callbacks, a reference cycle that Python's collector cannot see).
So a process that builds one arm diagram per sample grows by about 45 MB per
build and 40 MB per simulated second, 0.17 GB per whole-body sample (IC and
MSEA), and after some 60 samples a Dask worker holds about 10 GB and is
paused (docs/campaigns.md, "Where the memory goes"). Nothing inside the
process can give that memory back; ending the process does.

:class:`SampleProcess` is one child Python process that runs calls (a
module-level function and its arguments, pickled) one after the other. After
each call it reports its resident memory; once that passes
``max_rss_bytes`` the child is ended and the next call starts a fresh one
(about 2-4 s to import pydrake and the scene again, once per ten or so
whole-body samples). The records do not depend on it: every sample carries
its own seed and the caches are pure.

:func:`call_in_sample_process` is what a Dask task calls: one
:class:`SampleProcess` per worker process. The limit is
:data:`DEFAULT_MAX_RSS_GB`, or the environment variable
``MSEA_DRAKE_SAMPLE_PROCESS_MAX_RSS_GB`` (set on the workers; ``0`` runs
every call in the worker itself, as before).

The protocol, on two pipes: the parent writes ``(function, args)`` to the
child's stdin; the child answers on a private pipe (its stdout is sent to
stderr, so that nothing a library prints can corrupt an answer) with
``(ok, value, rss_bytes)``, ``value`` being the result or, if the call
raised, the traceback's text. The child ends when its stdin closes, and by
itself when its parent is gone.
"""

import os
import pickle
import struct
import subprocess
import sys
import threading
import time
import traceback
from pathlib import Path

#: The child's resident memory [GB] past which it is replaced after a call.
#: A whole-body arm sample's child starts near 0.4 GB and adds about
#: 0.17 GB per sample, so this is a fresh child every ten or so of them.
DEFAULT_MAX_RSS_GB = 2.0

#: The environment variable that overrides :data:`DEFAULT_MAX_RSS_GB` [GB].
MAX_RSS_ENV = "MSEA_DRAKE_SAMPLE_PROCESS_MAX_RSS_GB"

_HEADER = struct.Struct("!Q")
_PACKAGE_PARENT = str(Path(__file__).resolve().parents[2])


def max_rss_bytes_from_env() -> int:
    """The limit in bytes: ``MSEA_DRAKE_SAMPLE_PROCESS_MAX_RSS_GB`` or the default.

    Raises:
        ValueError: the variable is not a number >= 0.
    """
    text = os.environ.get(MAX_RSS_ENV)
    if text is None or not text.strip():
        gigabytes = DEFAULT_MAX_RSS_GB
    else:
        try:
            gigabytes = float(text)
        except ValueError:
            gigabytes = float("nan")
        if not gigabytes >= 0.0:
            raise ValueError(
                f"{MAX_RSS_ENV} = {text!r} is out of range: it must be a number of GB >= 0 "
                "(0 runs the samples in the worker itself)"
            )
    return int(gigabytes * 1e9)


def resident_bytes() -> int:
    """This process's resident memory now [bytes] (Linux ``/proc``; else its peak)."""
    try:
        with open("/proc/self/statm") as statm:
            pages = int(statm.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _write(stream, payload: bytes) -> None:
    stream.write(_HEADER.pack(len(payload)))
    stream.write(payload)
    stream.flush()


def _read(stream) -> bytes | None:
    header = stream.read(_HEADER.size)
    if len(header) < _HEADER.size:
        return None
    (size,) = _HEADER.unpack(header)
    payload = stream.read(size)
    if len(payload) < size:
        return None
    return payload


def _dumps(value) -> bytes:
    # cloudpickle (a dependency of distributed) also carries functions that
    # pickle cannot name, as Dask does; plain pickle where it is absent.
    try:
        import cloudpickle
    except ImportError:
        return pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
    return cloudpickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)


class SampleProcessError(RuntimeError):
    """A call failed in the child process, or the child died during it."""


class SampleProcess:
    """One child process that runs calls and is replaced past a memory limit.

    Args:
        max_rss_bytes: the child's resident memory [bytes] past which it is
            ended after a call, > 0.

    Attributes:
        starts: how many children were started so far.
        last_rss_bytes: the child's resident memory after the last call
            [bytes] (0 before the first).
    """

    def __init__(self, max_rss_bytes: int):
        if not max_rss_bytes > 0:
            raise ValueError(f"max_rss_bytes = {max_rss_bytes!r} is out of range: it must be > 0")
        self.max_rss_bytes = int(max_rss_bytes)
        self.starts = 0
        self.last_rss_bytes = 0
        self._child = None
        self._answers = None
        self._lock = threading.Lock()

    @property
    def pid(self) -> int | None:
        """The current child's process id, or None if none runs."""
        return None if self._child is None else self._child.pid

    def _start(self) -> None:
        read_fd, write_fd = os.pipe()
        env = dict(os.environ)
        # The child imports this package, and the calls' modules, from where
        # the parent does: its whole module search path.
        search_path = [_PACKAGE_PARENT] + [p for p in sys.path if p and os.path.isdir(p)]
        env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(search_path))
        try:
            self._child = subprocess.Popen(
                [sys.executable, "-m", __name__, str(write_fd), str(os.getpid())],
                stdin=subprocess.PIPE,
                pass_fds=(write_fd,),
                env=env,
            )
        finally:
            os.close(write_fd)
        self._answers = os.fdopen(read_fd, "rb")
        self.starts += 1

    def call(self, function, *args):
        """``function(*args)`` in the child; its result.

        Args:
            function: a module-level function (pickled by reference).
            *args: its arguments (pickled).

        Returns:
            What it returned.

        Raises:
            SampleProcessError: it raised (the message holds the child's
                traceback), or the child died during the call.
        """
        with self._lock:
            if self._child is None:
                self._start()
            try:
                _write(self._child.stdin, _dumps((function, args)))
                answer = _read(self._answers)
            except (BrokenPipeError, OSError):
                answer = None
            if answer is None:
                # The pipe closes as the child exits, a moment before its
                # exit status can be read: wait for it (poll() raced here).
                try:
                    code = self._child.wait(timeout=10.0)
                except subprocess.TimeoutExpired:
                    code = None
                self.close()
                raise SampleProcessError(
                    f"the sample process died during the call (exit code {code})"
                )
            ok, value, rss = pickle.loads(answer)
            self.last_rss_bytes = rss
            if rss > self.max_rss_bytes:
                self.close()
            if not ok:
                raise SampleProcessError(f"the call raised in the sample process:\n{value}")
            return value

    def close(self) -> None:
        """Ends the child (if one runs): its stdin closes and it exits."""
        child, answers = self._child, self._answers
        self._child = self._answers = None
        if child is None:
            return
        try:
            child.stdin.close()
        except OSError:
            pass
        try:
            child.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
        answers.close()


_PROCESS: SampleProcess | None = None
_PROCESS_LOCK = threading.Lock()


def call_in_sample_process(function, *args):
    """``function(*args)`` in this process's :class:`SampleProcess` (the Dask tasks' call).

    With ``MSEA_DRAKE_SAMPLE_PROCESS_MAX_RSS_GB=0`` the call runs here.
    """
    global _PROCESS
    limit = max_rss_bytes_from_env()
    if limit == 0:
        return function(*args)
    with _PROCESS_LOCK:
        if _PROCESS is None or _PROCESS.max_rss_bytes != limit:
            if _PROCESS is not None:
                _PROCESS.close()
            _PROCESS = SampleProcess(limit)
        process = _PROCESS
    return process.call(function, *args)


def _watch_parent(parent_pid: int) -> None:
    # A worker killed by its nanny leaves its child behind; the child then
    # stops within a second instead of finishing its sample for nobody.
    while True:
        if os.getppid() != parent_pid:
            os._exit(3)
        time.sleep(1.0)


def _child_main(answer_fd: int, parent_pid: int) -> None:
    answers = os.fdopen(answer_fd, "wb")
    # Whatever is printed goes to stderr, never into an answer.
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True).start()
    requests = sys.stdin.buffer
    while True:
        request = _read(requests)
        if request is None:
            return
        try:
            function, args = pickle.loads(request)
            answer = (True, function(*args))
        except BaseException:
            answer = (False, traceback.format_exc(limit=12))
        try:
            payload = pickle.dumps((*answer, resident_bytes()), protocol=pickle.HIGHEST_PROTOCOL)
        except Exception:
            text = traceback.format_exc(limit=4)
            payload = pickle.dumps((False, f"the result cannot be pickled:\n{text}", 0))
        _write(answers, payload)


if __name__ == "__main__":
    _child_main(int(sys.argv[1]), int(sys.argv[2]))
