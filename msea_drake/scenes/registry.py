"""The scene registry: one row per scene, and the campaign hooks.

Each scene is a folder (``msea_drake/scenes/NAME/``) and one ``SceneSpec`` row
in ``SCENES`` below. The row owns everything the rest of the package asks of
a scene: its scenario type and loader, its diagram builder and simulate, the
controllers it offers, its job (the ``msea-drake`` subcommand that runs it:
name, help, options, the function that runs it), its live viewer, the extra
lines of ``msea-drake describe``, its campaign module and its packaged YAMLs.
``msea_drake/cli.py`` generates its subcommands and their help from the rows
and names no scene itself. The row names its functions as ``"module:name"``
(relative to the scene's package), so reading the table imports nothing;
``SceneSpec.get(field)`` imports on use.

The campaign hooks: a scene's campaign module (the row's ``campaign``) calls
``register_scene(name, run_sample, ...)`` when imported (on first use), so
``msea-drake campaign --scene NAME`` finds it. ``run_sample(scenario,
controller_name) -> dict`` builds that scene's diagram for one controller,
simulates it and returns its metrics (a dict like one controller entry of the
paper job's ``summary.json``; an optional ``"violations"`` list of dicts is
taken out and recorded separately)::

    from msea_drake.scenes.registry import register_scene
    register_scene("arm", run_sample, default_spread=..., load_scenario=...,
                   controllers=ARM_CONTROLLER_NAMES)

``run_sample`` must be a module-level function: Dask ships it to the workers
by reference.
"""

import dataclasses
import importlib
import importlib.util
from collections.abc import Callable
from pathlib import Path

from msea_drake.config import packaged_scenarios
from msea_drake.controllers.registry import CONTROLLER_NAMES
from msea_drake.diagrams.meshcat_server import HOST_HELP, LOCALHOST

#: Every controller name a campaign knows (a scene supports a subset).
KNOWN_CONTROLLERS = CONTROLLER_NAMES

#: The kinds of a job option (``CliOption.kind``) the command line knows.
OPTION_KINDS = ("path", "seed", "positive", "controllers", "flag", "choice", "text")


@dataclasses.dataclass(frozen=True)
class CliOption:
    """One option of a scene's job subcommand.

    Attributes:
        flag: the option, e.g. ``"--out"``.
        kind: one of ``OPTION_KINDS``: ``path`` (a Path), ``seed`` (an
            integer >= 0), ``positive`` (a finite number > 0),
            ``controllers`` (a comma-separated subset of the scene's
            controllers, default its default controllers; the help is
            generated when ``help`` is empty), ``flag`` (store_true),
            ``choice`` (one of ``choices``), ``text`` (a string, e.g. a
            host name).
        help: the ``--help`` line.
        default: the value without the option.
        choices: the values of a ``choice``.
    """

    flag: str
    kind: str
    help: str = ""
    default: object = None
    choices: tuple | None = None

    def __post_init__(self):
        if self.kind not in OPTION_KINDS:
            raise ValueError(
                f"kind = {self.kind!r} is not allowed: it must be one of {OPTION_KINDS}"
            )


@dataclasses.dataclass(frozen=True)
class JobCommand:
    """A scene's own ``msea-drake`` subcommand (e.g. ``msea-drake paper``).

    Attributes:
        command: the subcommand's name.
        help: its line in ``msea-drake --help``; ``{controllers}`` stands for
            the scene's default controllers ("IC, SEA and MSEA").
        description: its ``--help`` text (``{controllers}`` as in help).
        options: its options, in the order ``--help`` lists them
            (``--debug`` is added after them).
        run: ``"module:name"`` of ``run(args, scenario) -> exit code``: runs
            the job on the loaded scenario (``args``: the parsed options).
    """

    command: str
    help: str
    description: str
    options: tuple
    run: str


@dataclasses.dataclass(frozen=True)
class SceneSpec:
    """One scene: a row of ``SCENES``.

    Functions and values are named ``"module:name"``, the module relative to
    ``package`` (a name with a dot in front: ``".scenario:Scenario"``) or
    absolute; ``get(field)`` imports and returns one.

    Attributes:
        name: the scene's name (``view NAME``, ``describe NAME``,
            ``campaign --scene NAME``).
        package: the scene's folder as a package.
        scenario_type: the scenario dataclass.
        load_scenario: ``load(path or None) -> scenario`` (None: the scene's
            default scenario).
        controllers: the tuple of controller names the scene offers.
        default_controllers: the tuple its job and campaign run by default.
        build: ``build(scenario, controller_name, ...)``: the scene's diagram.
        simulate: ``simulate(built, ...)``: runs a built diagram, returns its log.
        campaign: the module that registers the scene's campaign hooks
            (``register_scene``) when imported.
        viewer: the live viewer class, ``Viewer(scenario, controller, host=,
            port=, realtime_rate=)`` with ``run(max_wall_s=)``.
        job: the scene's own subcommand.
        scenarios: the scene's packaged YAMLs in ``msea_drake/scenarios/``, its
            default scenario (``load_scenario(None)``) first.
        view_note: a note after the scene's name in ``view``'s help.
        tagline: what ``msea-drake`` does, for its ``--help`` (the default
            scene's; ``{controllers}`` as in JobCommand.help).
        describe_lines: ``lines(scenario) -> list of str``, derived values
            ``describe`` adds for this scene (None: none).
        default: the scene of ``view`` and ``describe`` without a name, whose
            job is the default command (exactly one row).
    """

    name: str
    package: str
    scenario_type: str
    load_scenario: str
    controllers: str
    default_controllers: str
    build: str
    simulate: str
    campaign: str
    viewer: str
    job: JobCommand
    scenarios: tuple = ()
    view_note: str = ""
    tagline: str = ""
    describe_lines: str | None = None
    default: bool = False

    def module_name(self, module: str) -> str:
        """The absolute module name (``module`` relative to the package if it starts with ".")."""
        return self.package + module if module.startswith(".") else module

    def resolve(self, ref: str):
        """The object ``ref`` (``"module:name"``) names, imported on use."""
        module, _, name = ref.partition(":")
        return getattr(importlib.import_module(self.module_name(module)), name)

    def get(self, field: str):
        """The object the row's ``field`` (e.g. ``"viewer"``) names, imported on use."""
        return self.resolve(getattr(self, field))


_SCENARIO_OPTION = "scenario YAML (default: the paper's)"

SLIDER = SceneSpec(
    name="slider",
    package="msea_drake.scenes.slider",
    scenario_type=".scenario:Scenario",
    load_scenario=".scenario:load_scenario",
    controllers=".scenario:CONTROLLER_NAMES",
    default_controllers=".scenario:CONTROLLER_NAMES",
    build=".diagram:build_slider_diagram",
    simulate=".diagram:simulate",
    campaign=".campaign",
    viewer=".viewer:LiveViewer",
    job=JobCommand(
        command="paper",
        help="run {controllers}; write summary.json, figures and replay.html",
        description=(
            "Simulate the scenario (default: the paper's Section V) with {controllers}, "
            "print the comparison table and the paper's claims, and write into --out: "
            "summary.json (metrics and claims), the figures of Figs. 8-12 and the safety "
            "metric, and replay.html, a self-contained Meshcat replay of the MSEA run that "
            "opens from disk. The replay is recorded without a server; use --meshcat for a "
            "live viewer."
        ),
        options=(
            CliOption("--out", "path", "output folder", Path("out/paper")),
            CliOption("--controllers", "controllers"),
            CliOption("--no-replay", "flag", "skip replay.html"),
            CliOption("--no-figures", "flag", "skip the PNG figures"),
            CliOption(
                "--meshcat",
                "flag",
                "show the MSEA run in a live Meshcat, print its URL and keep it open until Ctrl-C",
            ),
            CliOption("--host", "text", f"with --meshcat: {HOST_HELP}", LOCALHOST),
            CliOption("--scenario", "path", _SCENARIO_OPTION),
            CliOption("--seed", "seed", "sensor-noise seed (>= 0)"),
            CliOption("--duration", "positive", "simulated time in s (> 0; default: 4 pi)"),
        ),
        run=".commands:run_paper_command",
    ),
    scenarios=("paper.yaml",),
    view_note="the paper's",
    tagline="run the paper's Section V comparison of {controllers}.",
    default=True,
)

ARM = SceneSpec(
    name="arm",
    package="msea_drake.scenes.arm",
    scenario_type=".scenario:ArmScenario",
    # Loaded and checked against its model (docs/robot_checks.md): a failed
    # check is bad input at load, for every command that loads it.
    load_scenario=".checks:load_checked_arm_scenario",
    controllers=".scenario:ARM_CONTROLLER_NAMES",
    default_controllers=".scenario:ARM_DEFAULT_CONTROLLERS",
    build=".diagram:build_arm_diagram",
    simulate=".diagram:simulate_arm",
    campaign=".campaign",
    viewer=".viewer:ArmLiveViewer",
    job=JobCommand(
        command="arm",
        help=(
            "run {controllers} on an arm next to a person (default: our 7-DOF Panda and a "
            "human hand; any arm from its model file, robot.model); write the results"
        ),
        description=(
            "Simulate the arm scenario (default: msea_drake/scenarios/arm.yaml): an arm "
            "(default: a Panda; any arm from its model file) sweeping its TCP through where a "
            "human hand reaches in, with {controllers} "
            "along the predicted contact direction u. Print a table and write into --out: "
            "summary.json (the paper job's metrics, the closing speed and effective mass at "
            "contact, per contact the ISO/TS 15066 body region, its transient force limit "
            "and the impact model), the figures, and replay.html (MSEA run, opens offline)."
        ),
        options=(
            CliOption("--out", "path", "output folder", Path("out/arm")),
            CliOption(
                "--contact",
                "choice",
                "contact model (default: the scenario's, hydroelastic with point fallback)",
                choices=("hydroelastic", "point"),
            ),
            CliOption("--controllers", "controllers"),
            CliOption("--scenario", "path", "arm scenario YAML (default: arm.yaml)"),
            CliOption("--seed", "seed", "sensor-noise seed (>= 0)"),
            CliOption("--duration", "positive", "simulated time in s (default: 6)"),
            CliOption("--no-replay", "flag", "skip replay.html"),
            CliOption("--no-figures", "flag", "skip the figures"),
        ),
        run=".commands:run_arm_command",
    ),
    # Every shipped arm*.yaml, the default arm.yaml first (sorted: "." < "_");
    # robots are data, so no robot's file is named here.
    scenarios=packaged_scenarios("arm"),
    view_note="--scenario then names an arm scenario",
    describe_lines=".commands:describe_lines",
)

#: The scene table: name -> row, in the order the command line lists them.
#: A new scene is its folder plus one row here (docs/campaigns.md, "Adding a scene").
SCENES: dict[str, SceneSpec] = {spec.name: spec for spec in (SLIDER, ARM)}


def scene_specs() -> tuple:
    """The rows of ``SCENES``, in order."""
    return tuple(SCENES.values())


def scene_spec(name: str) -> SceneSpec:
    """The row of scene ``name``.

    Raises:
        ValueError: for a name that has no row.
    """
    if name not in SCENES:
        raise ValueError(f"scene = {name!r} is not allowed: it must be one of {list(SCENES)}")
    return SCENES[name]


def default_scene() -> SceneSpec:
    """The row marked ``default`` (the first row if none is)."""
    return next((spec for spec in SCENES.values() if spec.default), next(iter(SCENES.values())))


def add_scene(spec: SceneSpec) -> SceneSpec:
    """Adds (or replaces) a row of ``SCENES``; returns it.

    Raises:
        ValueError: if its job's command is another scene's, or a second
            row is marked default.
    """
    for other in SCENES.values():
        if other.name == spec.name:
            continue
        if other.job.command == spec.job.command:
            raise ValueError(
                f"job command {spec.job.command!r} of scene {spec.name!r} is not allowed: "
                f"scene {other.name!r} has it"
            )
        if other.default and spec.default:
            raise ValueError(f"scene {spec.name!r} cannot be the default: scene {other.name!r} is")
    SCENES[spec.name] = spec
    return spec


def remove_scene(name: str) -> None:
    """Removes the row of scene ``name`` (and its campaign hooks), if any."""
    SCENES.pop(name, None)
    _SCENES.pop(name, None)


def campaign_modules() -> dict:
    """Scene name -> the module that registers its campaign hooks."""
    return {spec.name: spec.module_name(spec.campaign) for spec in SCENES.values()}


#: Module that registers each built-in scene when imported.
SCENE_MODULES = campaign_modules()

#: The scenes, in the order the command line lists them (``view``, ``describe``,
#: ``campaign --scene``).
SCENE_NAMES = tuple(SCENES)

#: Why a controller a scene lacks is missing (for the error message), for
#: controllers that are known but not available everywhere yet.
PENDING_CONTROLLERS: dict[str, str] = {}


@dataclasses.dataclass(frozen=True)
class CampaignSpec:
    """A scene's campaign hooks (``register_scene``).

    Attributes:
        name: the ``--scene`` name.
        run_sample: ``run_sample(scenario, controller_name) -> dict`` of metrics.
        default_spread: the Spread used without ``--vary``.
        controllers: the controller names ``run_sample`` accepts.
        load_scenario: ``load_scenario(path or None) -> scenario``: the base
            scenario (``--scenario``; None: the scene's default).
        description: one line for ``--help`` and the docs.
        reproduce_command: ``(scenario_path, scenario, controller, out_dir)
            -> str``, the command line that re-runs one sample's controller
            (violations.csv); None: the paper job's (``msea-drake paper``).
        default_duration_s: simulated time per run (s) without
            ``--duration``; None: the base scenario's own ``duration_s``.
        default_controllers: what a campaign runs without
            ``--controllers`` (a subset of ``controllers``); None: all of
            ``controllers``.
        spreads: name -> Spread, the scene's named spreads besides the
            default (``--spread NAME``).
        check_sample: ``check_sample(scenario)``, raising ``ScenarioError``
            for a drawn scenario that the scene's job would refuse (the
            arm's pre-run checks); None: none. The falsify search does not
            count a refused trial, so its worst files rerun with the job.
    """

    name: str
    run_sample: Callable
    default_spread: object
    controllers: tuple
    load_scenario: Callable
    description: str = ""
    reproduce_command: Callable | None = None
    default_duration_s: float | None = None
    default_controllers: tuple | None = None
    spreads: dict = dataclasses.field(default_factory=dict)
    check_sample: Callable | None = None

    def __post_init__(self):
        if self.default_controllers is not None and not set(self.default_controllers) <= set(
            self.controllers
        ):
            raise ValueError(
                f"default_controllers = {self.default_controllers!r} is not allowed: it must be "
                f"a subset of controllers = {self.controllers!r}"
            )

    @property
    def campaign_controllers(self) -> tuple:
        """What a campaign runs without ``--controllers``."""
        return self.controllers if self.default_controllers is None else self.default_controllers


_SCENES: dict[str, CampaignSpec] = {}


def register_scene(
    name: str,
    run_sample: Callable,
    *,
    default_spread,
    controllers: tuple = CONTROLLER_NAMES,
    load_scenario: Callable,
    description: str = "",
    reproduce_command: Callable | None = None,
    default_duration_s: float | None = None,
    default_controllers: tuple | None = None,
    spreads: dict | None = None,
    check_sample: Callable | None = None,
) -> CampaignSpec:
    """Registers (or replaces) a scene's campaign hooks; returns them (fields as in CampaignSpec).

    This is the campaign's one registration point (see docs/campaigns.md,
    "Adding a scene"): call it from the module the scene's row names as ``campaign``.
    """
    spec = CampaignSpec(
        name,
        run_sample,
        default_spread,
        tuple(controllers),
        load_scenario,
        description,
        reproduce_command,
        default_duration_s,
        None if default_controllers is None else tuple(default_controllers),
        dict(spreads or {}),
        check_sample,
    )
    _SCENES[name] = spec
    return spec


def registered_scene(name: str) -> CampaignSpec | None:
    """The scene ``name`` if it is registered in this process, else None (no import)."""
    return _SCENES.get(name)


def get_scene(name: str) -> CampaignSpec:
    """The campaign hooks of scene ``name`` (importing its campaign module on first use).

    Raises:
        ValueError: for an unknown scene, or one whose module does not exist
            yet (the message says so).
    """
    modules = campaign_modules()
    if name not in _SCENES and name in modules:
        try:
            importlib.import_module(modules[name])
        except ModuleNotFoundError as error:
            if error.name != modules[name]:
                raise
            raise ValueError(
                f"scene {name!r} is not available yet: no module {modules[name]} registers "
                "it (it plugs in by calling msea_drake.scenes.registry.register_scene); the "
                f"available scenes are {available_scenes()}"
            ) from None
    if name not in _SCENES:
        raise ValueError(
            f"scene = {name!r} is not allowed: it must be one of {available_scenes()} "
            f"(known: {sorted(set(modules) | set(_SCENES))})"
        )
    return _SCENES[name]


def available_scenes() -> list[str]:
    """Scenes that are registered or whose module can be imported."""
    names = set(_SCENES)
    for name, module in campaign_modules().items():
        if importlib.util.find_spec(module) is not None:
            names.add(name)
    return sorted(names)


def scene_spread(spec: CampaignSpec, name: str | None):
    """The scene's spread ``name`` ("default" or None: its default spread).

    Raises:
        ValueError: for a name the scene does not have, listing the ones it has.
    """
    if name is None or name == "default":
        return spec.default_spread
    if name not in spec.spreads:
        raise ValueError(
            f"--spread {name!r} is not available for scene {spec.name!r}: it must be one of "
            f"{['default', *sorted(spec.spreads)]}"
        )
    return spec.spreads[name]


def check_controllers(spec: CampaignSpec, names) -> tuple:
    """The controller names, upper-cased, or a ValueError saying why one is missing."""
    result = []
    for raw in names:
        name = raw.strip().upper()
        if not name:
            continue
        if name not in spec.controllers:
            reason = PENDING_CONTROLLERS.get(name)
            if reason is None and name not in KNOWN_CONTROLLERS:
                reason = f"it is not a known controller ({', '.join(KNOWN_CONTROLLERS)})"
            elif reason is None:
                reason = f"scene {spec.name!r} does not provide it"
            raise ValueError(
                f"controller {name!r} is not available for scene {spec.name!r}: {reason}; "
                f"use a subset of {','.join(spec.controllers)}"
            )
        if name not in result:
            result.append(name)
    if not result:
        raise ValueError("at least one controller is needed")
    return tuple(result)
