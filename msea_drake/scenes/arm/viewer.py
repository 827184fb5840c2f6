"""``msea-drake view arm``: the arm scenario live in Meshcat, restarting at the end.

Shows the scenario's arm (any arm from its model file; our Panda by
default), the table and the person, the contact forces and hydroelastic
patches (Drake's ContactVisualizer), and the critical obstacle's bubbles along
u in stage colours (``ArmBubbleVisualizer``); with ``sensor.kind:
depth_camera`` also the camera's person points, coloured by part, and its
frustum (``msea_drake.perception.cloud_visualizer``, under ``/msea/camera``;
each new frame replaces the last). Buttons: "Restart", "Pause /
resume" and "Switch controller" (through the arm's controllers in the
controller table's order, IC -> SEA -> SSM -> PFL -> MSEA -> IC, rebuilt on
the next start); a slider sets the real-time rate. The camera is the scene's
framing (``msea_drake.scenes.arm.scene_framing.frame_scene``): a live run's
first contact is not known when it starts, and the camera is the user's to
move once it runs; the recorded replay opens on its first contact instead.
"""

import time

from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from msea_drake.controllers.registry import MSEA
from msea_drake.core.validation import require_choice
from msea_drake.diagrams.meshcat_server import start_meshcat
from msea_drake.scenes.arm.diagram import build_arm_diagram
from msea_drake.scenes.arm.scenario import ARM_CONTROLLER_NAMES, ArmScenario

RESTART_BUTTON = "Restart"
PAUSE_BUTTON = "Pause / resume"
SWITCH_BUTTON = "Switch controller"
RATE_SLIDER = "real-time rate"
#: Simulated time advanced between two looks at the buttons (s).
_CHUNK_S = 0.05


def next_controller(name: str) -> str:
    """The controller after ``name`` in ``ARM_CONTROLLER_NAMES``, cyclically.

    The arm's list (every controller of the table), not the slider's, which
    has no PFL.
    """
    index = ARM_CONTROLLER_NAMES.index(name)
    return ARM_CONTROLLER_NAMES[(index + 1) % len(ARM_CONTROLLER_NAMES)]


class ArmLiveViewer:
    """Runs the arm scenario in a live Meshcat until stopped (module doc)."""

    def __init__(
        self,
        scenario: ArmScenario,
        controller: str = MSEA,
        *,
        host: str = "localhost",
        port: int | None = None,
        realtime_rate: float = 1.0,
        meshcat: Meshcat | None = None,
    ):
        self._scenario = scenario
        self._controller = require_choice("controller", controller, ARM_CONTROLLER_NAMES)
        self.meshcat = meshcat if meshcat is not None else start_meshcat(host, port)
        self._rate = realtime_rate
        self.runs = 0

    def _add_controls(self) -> None:
        meshcat = self.meshcat
        for button in (RESTART_BUTTON, PAUSE_BUTTON, SWITCH_BUTTON):
            meshcat.AddButton(button)
        meshcat.AddSlider(RATE_SLIDER, 0.0, 2.0, 0.05, self._rate)

    def run(self, max_wall_s: float | None = None, printer=print) -> None:
        """Runs (and restarts) until Ctrl-C or ``max_wall_s`` wall seconds."""
        printer(f"Meshcat: {self.meshcat.web_url()} ({self._controller}; Ctrl-C to quit)")
        start = time.monotonic()
        clicks = dict.fromkeys((RESTART_BUTTON, PAUSE_BUTTON, SWITCH_BUTTON), 0)
        paused = False
        while max_wall_s is None or time.monotonic() - start < max_wall_s:
            self.meshcat.Delete()
            self.meshcat.DeleteAddedControls()
            self._add_controls()
            clicks = dict.fromkeys(clicks, 0)
            built = build_arm_diagram(self._scenario, self._controller, meshcat=self.meshcat)
            simulator = Simulator(built.diagram)
            built.scene.set_initial_state(simulator.get_mutable_context())
            simulator.Initialize()
            self.runs += 1
            restart = False
            while simulator.get_context().get_time() < self._scenario.duration_s:
                if max_wall_s is not None and time.monotonic() - start >= max_wall_s:
                    return
                now = {name: self.meshcat.GetButtonClicks(name) for name in clicks}
                if now[SWITCH_BUTTON] > clicks[SWITCH_BUTTON]:
                    self._controller = next_controller(self._controller)
                    printer(f"controller: {self._controller}")
                    restart = True
                if now[RESTART_BUTTON] > clicks[RESTART_BUTTON]:
                    restart = True
                if now[PAUSE_BUTTON] > clicks[PAUSE_BUTTON]:
                    paused = not paused
                clicks = now
                if restart:
                    break
                if paused:
                    time.sleep(0.05)
                    continue
                simulator.set_target_realtime_rate(self.meshcat.GetSliderValue(RATE_SLIDER))
                simulator.AdvanceTo(
                    min(simulator.get_context().get_time() + _CHUNK_S, self._scenario.duration_s)
                )
