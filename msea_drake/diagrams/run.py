"""Starting and finishing a run of a built diagram (slider or arm).

Both ``the slider's simulate`` and ``arm.simulate_arm`` run a built diagram the
same way: a Simulator at the scene's initial state, the sensor's random
sources seeded, and an optional Meshcat recording around the run. The
built object needs ``diagram``, ``scene`` (with ``set_initial_state``) and
``visualizer`` (a MeshcatVisualizer or None).
"""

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
