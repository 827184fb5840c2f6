"""The scene registry: what a campaign simulates.

A scene is a name ("slider", "arm"), a ``run_sample(scenario,
controller_name) -> dict`` function that builds that scene's diagram for one
controller, simulates it and returns its metrics (a dict like one controller
entry of the paper job's ``summary.json``; an optional ``"violations"`` list
of dicts is taken out and recorded separately), a default spread and the
controllers it supports. A new scene plugs in by registering itself::

    from msea_drake.scenes.registry import register_scene
    register_scene("arm", run_sample, default_spread=..., load_scenario=...,
                   controllers=ARM_CONTROLLER_NAMES)

in a module named in ``SCENE_MODULES`` (imported on first use), so
``msea-drake campaign --scene arm`` finds it. ``run_sample`` must be a
module-level function: Dask ships it to the workers by reference.
"""

import dataclasses
import importlib
import importlib.util
from collections.abc import Callable

from msea_drake.controllers.registry import CONTROLLER_NAMES

#: Every controller name a campaign knows (a scene supports a subset).
KNOWN_CONTROLLERS = CONTROLLER_NAMES

#: Module that registers each built-in scene when imported.
SCENE_MODULES = {
    "slider": "msea_drake.scenes.slider.campaign",
    "arm": "msea_drake.scenes.arm.campaign",
}

#: The scenes, in the order the command line lists them (``view``, ``describe``,
#: ``campaign --scene``).
SCENE_NAMES = tuple(SCENE_MODULES)

#: Why a controller a scene lacks is missing (for the error message), for
#: controllers that are known but not available everywhere yet.
PENDING_CONTROLLERS: dict[str, str] = {}


@dataclasses.dataclass(frozen=True)
class SceneSpec:
    """A registered scene.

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


_SCENES: dict[str, SceneSpec] = {}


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
) -> SceneSpec:
    """Registers (or replaces) a scene; returns its spec (fields as in SceneSpec).

    This is the campaign's one registration point (see docs/campaigns.md,
    "Adding a scene"): call it from the module ``SCENE_MODULES[name]`` names.
    """
    spec = SceneSpec(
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
    )
    _SCENES[name] = spec
    return spec


def registered_scene(name: str) -> SceneSpec | None:
    """The scene ``name`` if it is registered in this process, else None (no import)."""
    return _SCENES.get(name)


def get_scene(name: str) -> SceneSpec:
    """The registered scene ``name`` (importing its module on first use).

    Raises:
        ValueError: for an unknown scene, or one whose module does not exist
            yet (the message says so).
    """
    if name not in _SCENES and name in SCENE_MODULES:
        try:
            importlib.import_module(SCENE_MODULES[name])
        except ModuleNotFoundError as error:
            if error.name != SCENE_MODULES[name]:
                raise
            raise ValueError(
                f"scene {name!r} is not available yet: no module {SCENE_MODULES[name]} registers "
                "it (it plugs in by calling msea_drake.scenes.registry.register_scene); the "
                f"available scenes are {available_scenes()}"
            ) from None
    if name not in _SCENES:
        raise ValueError(
            f"scene = {name!r} is not allowed: it must be one of {available_scenes()} "
            f"(known: {sorted(set(SCENE_MODULES) | set(_SCENES))})"
        )
    return _SCENES[name]


def available_scenes() -> list[str]:
    """Scenes that are registered or whose module can be imported."""
    names = set(_SCENES)
    for name, module in SCENE_MODULES.items():
        if importlib.util.find_spec(module) is not None:
            names.add(name)
    return sorted(names)


def scene_spread(spec: SceneSpec, name: str | None):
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


def check_controllers(spec: SceneSpec, names) -> tuple:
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
