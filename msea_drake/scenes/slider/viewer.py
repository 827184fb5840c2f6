"""Live, interactive Meshcat viewing: ``msea-drake view``.

:class:`LiveViewer` runs a scenario in (a multiple of) real time in a Meshcat
page and restarts it at the end, until Ctrl-C. The page has

- sliders for the main limits: E_max, E_SAFE, P_SAFE, the free-motion
  (Stage I) stiffness k_M and the obstacle's amplitude and angular frequency;
  they take effect at the next (re)start;
- buttons: "Restart", "Pause / resume" and "Switch controller" (IC -> SEA ->
  MSEA -> IC), also on the keys R, Space and C.

The scene shows the robot and the obstacle, the braking bubble d_R and the
obstacle bubble d_O coloured by stage (green I, yellow II, red III, grey-blue
for IC and SEA, which have no stages) and two bars: E_tot against E_max
(purple) and the tank energy against H(0) (cyan), with a legend.

Slider settings are checked as soon as they change (every :meth:`step`). A
combination that the scenario validation refuses (e.g. E_SAFE >= E_max) is
reported in the page (a red notice in the scene, ``NOTICE_PATH``) and on
stdout, and the sliders are set back to the last accepted values. The
browser clamps a typed value to the slider's range before the server sees it;
a slider that lands on an end of its range is therefore reported as well, so
a clamped value is never taken silently.

Meshcat is served by Drake's own thread; everything else, including
:meth:`LiveViewer.step`, runs in the caller's thread.
"""

import dataclasses
import time

from pydrake.common import RandomGenerator
from pydrake.geometry import Meshcat, Rgba
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from msea_drake.controllers.registry import MSEA
from msea_drake.core.validation import require_choice, require_non_negative, require_positive
from msea_drake.diagrams.meshcat_server import start_meshcat
from msea_drake.scenes.slider.diagram import build_slider_diagram
from msea_drake.scenes.slider.scenario import CONTROLLER_NAMES, Scenario
from msea_drake.systems.meshcat_text import image_plane, notice_png

RESTART_BUTTON = "Restart"
PAUSE_BUTTON = "Pause / resume"
SWITCH_BUTTON = "Switch controller"
#: Scene path of the notice shown when slider values are refused or clamped.
NOTICE_PATH = "/viewer/notice"
#: Where the notice stands (world frame, m): above the legend of
#: ``msea_drake.diagrams.visualization``, in view of its camera.
NOTICE_ORIGIN_M = (-2.6, 0.0, 3.35)
NOTICE_WIDTH_M = 6.6


@dataclasses.dataclass(frozen=True)
class SliderSpec:
    """One Meshcat slider bound to a scenario field (``section.field``)."""

    label: str
    field: str
    minimum: float
    maximum: float
    step: float


# Labels fit on one line of Meshcat's control panel (about 94 px; checked by
# tests/test_browser_paper.py). "Stage I k" is MSEA's free-motion stiffness
# k_M, not the contact stiffness k_m of eq. (3).
SLIDERS = (
    SliderSpec("E_max [J]", "msea.max_energy_J", 2.5, 30.0, 0.5),
    SliderSpec("E_SAFE [J]", "msea.safe_energy_J", 0.1, 5.0, 0.1),
    SliderSpec("P_SAFE [W]", "msea.safe_power_W", 0.1, 10.0, 0.1),
    SliderSpec("Stage I k [N/m]", "msea.free_motion_stiffness_N_per_m", 100.0, 1000.0, 10.0),
    SliderSpec("obstacle A [m]", "obstacle.path.amplitude_m", -1.5, 1.5, 0.05),
    SliderSpec("obstacle ω [rad/s]", "obstacle.path.angular_frequency_rad_per_s", 0.0, 3.0, 0.05),
)


def _get(scenario, field):
    value = scenario
    for name in field.split("."):
        value = getattr(value, name)
    return value


class LiveViewer:
    """Runs a scenario live in Meshcat with sliders and buttons.

    Args:
        scenario: the scenario to run (the sliders start at its values).
        controller: the one of ``CONTROLLER_NAMES`` to start with.
        meshcat: an existing Meshcat, or None to create one on host/port.
        host: Meshcat host when creating one ("localhost": this machine
            only; "*" or "0.0.0.0": every interface, so anyone who can reach
            the machine can open the scene and use its controls).
        port: Meshcat port when creating one (None: Drake's default search
            from 7000; 0: any free port).
        realtime_rate: simulated seconds per wall second (> 0), or 0 to run as
            fast as possible.
        chunk_s: simulated time advanced per :meth:`step` (s).
        printer: where messages go.
    """

    def __init__(
        self,
        scenario: Scenario,
        controller: str = MSEA,
        *,
        meshcat: Meshcat | None = None,
        host: str = "localhost",
        port: int | None = None,
        realtime_rate: float = 1.0,
        chunk_s: float = 0.05,
        printer=print,
    ):
        require_choice("controller", controller, CONTROLLER_NAMES)
        require_non_negative("realtime_rate", realtime_rate)
        require_positive("chunk_s", chunk_s)
        self._base_scenario = scenario
        self.controller = controller
        self.realtime_rate = realtime_rate
        self.chunk_s = chunk_s
        self._printer = printer
        if meshcat is None:
            meshcat = start_meshcat(host, port)
        self.meshcat = meshcat
        for spec in SLIDERS:
            meshcat.AddSlider(
                spec.label,
                spec.minimum,
                spec.maximum,
                spec.step,
                float(_get(self._base_scenario, spec.field)),
            )
        meshcat.AddButton(RESTART_BUTTON, "KeyR")
        meshcat.AddButton(PAUSE_BUTTON, "Space")
        meshcat.AddButton(SWITCH_BUTTON, "KeyC")
        self._clicks = {name: 0 for name in (RESTART_BUTTON, PAUSE_BUTTON, SWITCH_BUTTON)}
        self.paused = False
        self.restarts = 0
        self.scenario = self._base_scenario
        #: The last slider values the validation accepted, by scenario field.
        self.accepted_values = self._slider_values()
        self._accepted_scenario = self._base_scenario
        #: The message shown in the page, or None.
        self.notice: str | None = None
        self.built = None
        self.simulator = None
        self.restart()

    @property
    def url(self) -> str:
        """The page to open in a browser."""
        return self.meshcat.web_url()

    def _slider_values(self) -> dict[str, float]:
        return {spec.field: float(self.meshcat.GetSliderValue(spec.label)) for spec in SLIDERS}

    def scenario_from_controls(self) -> Scenario:
        """The base scenario with the current slider values applied.

        Raises:
            ValueError: if the combination is not a valid scenario.
        """
        return self._base_scenario.with_values(self._slider_values())

    def check_controls(self) -> str | None:
        """Validates changed slider values; refuses or reports them in the page.

        A valid combination becomes the one the next (re)start uses. A refused
        one sets the sliders back to the last accepted values. Either way the
        page shows a notice when a value was refused or sits at an end of its
        slider's range (where the browser clamps typed values).

        Returns:
            The notice now shown, or None.
        """
        values = self._slider_values()
        if values == self.accepted_values:
            return self.notice
        at_limit = [
            f"{spec.label} = {values[spec.field]:g} is the end of its range "
            f"[{spec.minimum:g}, {spec.maximum:g}]: a typed value beyond it is clamped to it."
            for spec in SLIDERS
            if values[spec.field] != self.accepted_values[spec.field]
            and values[spec.field] in (spec.minimum, spec.maximum)
        ]
        try:
            scenario = self.scenario_from_controls()
        except ValueError as error:
            for spec in SLIDERS:
                self.meshcat.SetSliderValue(spec.label, self.accepted_values[spec.field])
            self._show_notice(
                f"Slider values refused: {error}. "
                "The sliders are back at the last accepted values.",
                *at_limit,
            )
            return self.notice
        self.accepted_values = values
        self._accepted_scenario = scenario
        self._show_notice(*at_limit)
        return self.notice

    def _show_notice(self, *messages: str) -> None:
        """Shows ``messages`` in the page and the terminal; none clears the notice."""
        text = " ".join(messages) or None
        if text == self.notice:
            return
        self.notice = text
        if text is None:
            self.meshcat.Delete(NOTICE_PATH)
            return
        self._printer(text)
        shape, _ = image_plane(notice_png(text, NOTICE_WIDTH_M), NOTICE_WIDTH_M, "notice")
        self.meshcat.SetObject(NOTICE_PATH, shape, Rgba(1.0, 1.0, 1.0, 1.0))
        self.meshcat.SetTransform(NOTICE_PATH, RigidTransform(list(NOTICE_ORIGIN_M)))

    def restart(self) -> None:
        """(Re)builds the diagram from the accepted slider values and starts at t = 0."""
        self.check_controls()
        self.scenario = self._accepted_scenario
        self.built = build_slider_diagram(self.scenario, self.controller, meshcat=self.meshcat)
        self.simulator = Simulator(self.built.diagram)
        context = self.simulator.get_mutable_context()
        self.built.diagram.SetRandomContext(context, RandomGenerator(int(self.scenario.seed)))
        self.built.scene.set_initial_state(context)
        self.simulator.set_target_realtime_rate(self.realtime_rate)
        self.simulator.Initialize()
        self.restarts += 1
        self._printer(f"running {self.controller} (restart {self.restarts})")

    def _new_clicks(self, name: str) -> int:
        clicks = self.meshcat.GetButtonClicks(name)
        new = clicks - self._clicks[name]
        self._clicks[name] = clicks
        return new

    def step(self) -> float:
        """Handles the buttons and advances one chunk (unless paused).

        Returns:
            The simulated time after the step (s).
        """
        switches = self._new_clicks(SWITCH_BUTTON)
        if switches:
            index = CONTROLLER_NAMES.index(self.controller)
            self.controller = CONTROLLER_NAMES[(index + switches) % len(CONTROLLER_NAMES)]
        if self._new_clicks(PAUSE_BUTTON) % 2:
            self.paused = not self.paused
            self._printer("paused" if self.paused else "resumed")
        if switches or self._new_clicks(RESTART_BUTTON):
            self.restart()
        else:
            self.check_controls()
        context = self.simulator.get_context()
        if self.paused:
            time.sleep(min(self.chunk_s, 0.05))
            return context.get_time()
        end_s = self.scenario.duration_s
        target_s = min(context.get_time() + self.chunk_s, end_s)
        self.simulator.AdvanceTo(target_s)
        if target_s >= end_s:
            self.restart()
        return self.simulator.get_context().get_time()

    def run(self, max_wall_s: float | None = None) -> None:
        """Steps until Ctrl-C (or for ``max_wall_s`` wall seconds)."""
        self._printer(f"Meshcat: {self.url} (Ctrl-C to quit)")
        start = time.perf_counter()
        try:
            while max_wall_s is None or time.perf_counter() - start < max_wall_s:
                self.step()
        except KeyboardInterrupt:
            self._printer("stopped")
