"""Live, interactive Meshcat viewing: ``msea-drake view``.

:class:`LiveViewer` runs a scenario in (a multiple of) real time in a Meshcat
page and restarts it at the end, until Ctrl-C. The page has

- sliders for the main limits: E_max, E_SAFE, P_SAFE, k_M and the obstacle's
  amplitude and angular frequency; they take effect at the next (re)start;
- buttons: "Restart", "Pause / resume" and "Switch controller" (IC -> SEA ->
  MSEA -> IC), also on the keys R, Space and C.

The scene shows the robot and the obstacle, the braking bubble d_R and the
obstacle bubble d_O coloured by stage (green I, yellow II, red III, grey-blue
for IC and SEA, which have no stages) and two bars: E_tot against E_max
(purple) and the tank energy against H(0) (cyan). Slider settings that the
scenario validation refuses (e.g. E_SAFE >= E_max) are reported on stdout and
the previous settings are kept.

Meshcat is served by Drake's own thread; everything else, including
:meth:`LiveViewer.step`, runs in the caller's thread.
"""

import dataclasses
import time

from pydrake.common import RandomGenerator
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import Simulator

from msea_drake.core.validation import require_choice, require_non_negative, require_positive
from msea_drake.diagrams.one_dof import build_one_dof_diagram
from msea_drake.scenario import CONTROLLER_NAMES, Scenario

RESTART_BUTTON = "Restart"
PAUSE_BUTTON = "Pause / resume"
SWITCH_BUTTON = "Switch controller"


@dataclasses.dataclass(frozen=True)
class SliderSpec:
    """One Meshcat slider bound to a scenario field (``section.field``)."""

    label: str
    field: str
    minimum: float
    maximum: float
    step: float


SLIDERS = (
    SliderSpec("E_max [J]", "msea.max_energy_J", 2.5, 30.0, 0.5),
    SliderSpec("E_SAFE [J]", "msea.safe_energy_J", 0.1, 5.0, 0.1),
    SliderSpec("P_SAFE [W]", "msea.safe_power_W", 0.1, 10.0, 0.1),
    SliderSpec("k_M [N/m]", "msea.free_motion_stiffness_N_per_m", 100.0, 1000.0, 10.0),
    SliderSpec("obstacle amplitude [m]", "obstacle.path.amplitude_m", -1.5, 1.5, 0.05),
    SliderSpec(
        "obstacle omega [rad/s]", "obstacle.path.angular_frequency_rad_per_s", 0.0, 3.0, 0.05
    ),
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
        controller: "IC", "SEA" or "MSEA" to start with.
        meshcat: an existing Meshcat, or None to create one on host/port.
        host: Meshcat host when creating one (e.g. "localhost", or "*" for
            all interfaces).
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
        controller: str = "MSEA",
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
            meshcat = Meshcat(MeshcatParams(host=host, port=port))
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
        self.built = None
        self.simulator = None
        self.restart()

    @property
    def url(self) -> str:
        """The page to open in a browser."""
        return self.meshcat.web_url()

    def scenario_from_controls(self) -> Scenario:
        """The base scenario with the current slider values applied.

        Raises:
            ValueError: if the combination is not a valid scenario.
        """
        return self._base_scenario.with_values(
            {spec.field: float(self.meshcat.GetSliderValue(spec.label)) for spec in SLIDERS}
        )

    def restart(self) -> None:
        """(Re)builds the diagram from the sliders and starts at t = 0."""
        try:
            self.scenario = self.scenario_from_controls()
        except ValueError as error:
            self._printer(f"slider settings refused, keeping the previous ones: {error}")
        self.built = build_one_dof_diagram(self.scenario, self.controller, meshcat=self.meshcat)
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
