"""Starting and finishing a run of a built diagram (slider or arm).

Both ``the slider's simulate`` and ``arm.simulate_arm`` run a built diagram the
same way: a Simulator at the scene's initial state, the sensor's random
sources seeded, and an optional Meshcat recording around the run. The
built object needs ``diagram``, ``scene`` (with ``set_initial_state``) and
``visualizer`` (a MeshcatVisualizer or None).
"""

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator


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
