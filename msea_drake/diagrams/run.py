"""Starting and finishing a run of a built diagram (slider or arm).

Both ``the slider's simulate`` and ``arm.simulate_arm`` run a built diagram the
same way: a Simulator at the scene's initial state, the sensor's random
sources seeded, and an optional Meshcat recording around the run. The
built object needs ``diagram``, ``scene`` (with ``set_initial_state``) and
``visualizer`` (a MeshcatVisualizer or None).
"""

import time

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus


def start_run(built, seed: int, record: bool) -> Simulator:
    """A Simulator at the scene's initial state with the random sources seeded.

    Args:
        built: a built diagram (``diagram``, ``scene``, ``visualizer``).
        seed: the sensor seed (>= 0).
        record: start a Meshcat recording (if the diagram has a visualizer).

    Returns:
        The Simulator; its Context is ``get_mutable_context()``.
    """
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    built.diagram.SetRandomContext(context, RandomGenerator(int(seed)))
    built.scene.set_initial_state(context)
    if record and built.visualizer is not None:
        built.visualizer.StartRecording()
    return simulator


def limit_wall_time(simulator: Simulator, wall_time_limit_s: float | None) -> None:
    """Stops a run whose wall time passes a limit, with an error naming it.

    A campaign's or a search's trial must not hold a worker for ever: a
    sampled scenario can make the contact solver crawl (issue 29's whole-body
    search met two draws that ran for over 15 minutes at 10 GB). Drake's
    Simulator calls the monitor after every step; past the limit it returns
    a failed status, and ``AdvanceTo`` raises a RuntimeError whose message
    names the limit, which the campaign records as the trial's error.

    Args:
        simulator: the run's Simulator.
        wall_time_limit_s: the limit (s) from this call on, > 0; None: none.
    """
    if wall_time_limit_s is None:
        return
    if not wall_time_limit_s > 0.0:
        raise ValueError(
            f"wall_time_limit_s = {wall_time_limit_s!r} is out of range: it must be > 0 or None"
        )
    deadline = time.perf_counter() + wall_time_limit_s
    failed = (
        f"the run passed its wall-time limit of {wall_time_limit_s:g} s "
        "(wall_time_limit_s) and was stopped"
    )

    def monitor(context):
        if time.perf_counter() > deadline:
            return EventStatus.Failed(None, failed)
        return EventStatus.DidNothing()

    simulator.set_monitor(monitor)


def finish_recording(built, record: bool) -> None:
    """Stops and publishes the recording that ``start_run`` started."""
    if record and built.visualizer is not None:
        built.visualizer.StopRecording()
        built.visualizer.PublishRecording()


def align_latched(values: np.ndarray, tick_times_s: np.ndarray | None = None) -> np.ndarray:
    """Re-times a latched (state) output's log onto the ticks that computed it.

    A logger publishing at t_k+1 sees what the tick at t_k latched (the
    update at t_k+1 runs after the publish). Column i of the result is the
    tick at time i; the last tick's values are only published at the next
    time, so the final column repeats the previous one.

    Args:
        values: the logged signal (rows x T).
        tick_times_s: the log's times (T,), to check against a row that
            holds the tick's own time (row 0, e.g. the controller's
            ``tick_time_s``); None: no check.

    Returns:
        The aligned copy.

    Raises:
        RuntimeError: if row 0 is not one log period behind ``tick_times_s``.
    """
    aligned = np.empty_like(values)
    aligned[:, :-1] = values[:, 1:]
    aligned[:, -1] = values[:, -1]
    if (
        tick_times_s is not None
        and aligned.shape[1] > 1
        and not np.allclose(aligned[0, :-1], tick_times_s[:-1], atol=1e-9)
    ):
        raise RuntimeError("controller telemetry is not latched one log period behind")
    return aligned
