"""The controller table: one :class:`ControllerSpec` per controller (docs/controllers.md).

Every list of controllers in the package derives from :data:`CONTROLLERS`:
the CLI's choices and help, each scene's runnable set and defaults, the
campaigns' defaults, the figures' colours and line styles, the docs tables
and the viewers' cycling order. A controller is its core file
(``msea_drake/core/``: a ``step`` function over ``ControllerState``, the
``msea_drake.core.controllers.Controller`` protocol) plus one row here.

The names that the claims compare (MSEA against IC and SEA, ...) are the
constants :data:`IC`, :data:`SEA`, :data:`SSM`, :data:`PFL` and :data:`MSEA`
below; no other module spells them.

This module sits above ``core`` (it imports the controllers and their
parameters) and below ``stack_config``, the scenes and the reports (they
read it). A factory receives the ``msea_drake.stack_config.StackConfig``
and reads only its own parameters (``params_key``) and the robot's limits.
"""

import contextlib
import dataclasses
from collections.abc import Callable

from msea_drake.core.controllers import ImpedanceController, MseaController, SeaController
from msea_drake.core.neighbour_guard import press_limit_N
from msea_drake.core.pfl import PflController
from msea_drake.core.ssm import SsmController
from msea_drake.core.validation import require_choice

#: What a scene can offer a controller (``ControllerSpec.needs`` / ``uses``):
#:
#: - "axis": the contact axis quantities each tick (``ControllerInput``:
#:   position, velocity and reference along u, m_u, F_m,u); every scene.
#: - "perception": the estimator's held distance and closing speed and the
#:   FSM's decision (stage, eq. 7's metric); every scene.
#: - "force_sensor": the measured interaction force F_I (the FSM's Stage III
#:   entry); every scene.
#: - "body_regions": the ISO/TS 15066 body region of each obstacle (PFL's
#:   cap); the arm only.
#: - "path_time_scaling": a reference the scene can slow down along its path
#:   (SSM on the arm, ``msea_drake.core.ssm.PathTimeScaling``); the arm only.
#: - "orthogonal_damping": the task controller's damping across u, for a
#:   baseline that limits the power of the whole motion (SEA on the arm).
#: - "neighbour_guard": the task controller's damper on the approach towards
#:   the obstacles other than the critical one (``msea_drake.core.neighbour_guard``;
#:   MSEA on the arm, where several parts of a person are in reach).
SCENE_OFFERS = (
    "axis",
    "perception",
    "force_sensor",
    "body_regions",
    "path_time_scaling",
    "orthogonal_damping",
    "neighbour_guard",
    "kinetic_guard",
)


@dataclasses.dataclass(frozen=True)
class PlotStyle:
    """How a controller is drawn.

    Attributes:
        color: its colour in the paper figures (``msea_drake.report``,
            the Okabe-Ito palette).
        tab_color: its colour in the campaign and arm figures (matplotlib's
            ``tab:`` palette).
        linestyle: its matplotlib line style in every figure.
    """

    color: str
    tab_color: str
    linestyle: str = "-"


@dataclasses.dataclass(frozen=True)
class ControllerSpec:
    """One controller: its name, parameters, factory, needs and plot style.

    Attributes:
        name: the name in CLIs, YAML lists, ``summary.json`` and figures.
        params_key: the YAML key (and ``StackConfig`` field) of its
            parameters.
        factory: ``factory(stack) -> controller`` with ``stack`` a
            ``msea_drake.stack_config.StackConfig``; the controller follows
            ``msea_drake.core.controllers.Controller``.
        needs: what it cannot run without (:data:`SCENE_OFFERS`); a scene that
            does not offer all of them does not list it.
        uses: what it uses where a scene offers it (the arm builds it in).
        style: its colours and line style.
        default_on_arm: whether ``msea-drake arm`` and the arm campaign run it
            without ``--controllers``.
        summary: one line for the CLI's help and the docs.
    """

    name: str
    params_key: str
    factory: Callable
    needs: tuple[str, ...]
    style: PlotStyle
    uses: tuple[str, ...] = ()
    default_on_arm: bool = True
    summary: str = ""

    def __post_init__(self):
        unknown = [need for need in (*self.needs, *self.uses) if need not in SCENE_OFFERS]
        if unknown:
            raise ValueError(
                f"controller {self.name!r}: unknown scene offers {unknown}; "
                f"choose from {SCENE_OFFERS}"
            )


def _ssm(stack):
    return SsmController(
        stack.robot,
        stack.ssm,
        govern_reference=stack.ssm_path is None,
        human_speed_margin_m_per_s=0.0
        if stack.ssm_path is None
        else stack.ssm_path.human_speed_margin_m_per_s,
    )


_BASE_NEEDS = ("axis", "perception", "force_sensor")


def keep_out_flags(stack) -> tuple[bool, ...]:
    """Per obstacle: whether its body region is one of MSEA's keep-out regions.

    Args:
        stack: a ``StackConfig`` (its ``body_regions``, in obstacle order,
            and ``msea.keep_out_regions``); no regions (the slider): none.
    """
    keep_out = set(stack.msea.keep_out_regions)
    return tuple(region is not None and region.name in keep_out for region in stack.body_regions)


def kinetic_guard_limit_J(spec, stack) -> float | None:
    """E_SAFE for the arm's Stage III kinetic guard, or None for a controller
    that does not use it (``msea_drake.core.kinetic_guard``).

    Args:
        spec: the controller's ``ControllerSpec``.
        stack: a ``StackConfig`` (its ``msea``).
    """
    return stack.msea.safe_energy_J if "kinetic_guard" in spec.uses else None


def press_limits_N(stack) -> tuple[float, ...]:
    """Per obstacle MSEA's press limit on a touching non-critical part (N).

    Eq. (20)'s steady bound sqrt(2 k_0 E): E_SAFE, or ``keep_out_energy_J``
    for a keep-out part (``msea_drake.core.neighbour_guard``, "The press
    limit").

    Args:
        stack: a ``StackConfig`` (its ``msea`` and ``body_regions``).
    """
    msea = stack.msea
    return tuple(
        press_limit_N(
            msea.contact_stiffness_N_per_m,
            msea.keep_out_energy_J if keep_out else msea.safe_energy_J,
        )
        for keep_out in keep_out_flags(stack)
    )


#: The controllers, in table order: the baselines first (IC, SEA, the
#: ISO/TS 15066 speed and separation monitoring baseline SSM of
#: ``msea_drake.core.ssm`` and its power and force limiting speed cap PFL of
#: ``msea_drake.core.pfl``), the paper's MSEA last. This order is the column
#: order of the jobs' tables and the viewers' cycling order.
CONTROLLERS: tuple[ControllerSpec, ...] = (
    ControllerSpec(
        name="IC",
        params_key="ic",
        factory=lambda stack: ImpedanceController(stack.robot, stack.ic),
        needs=_BASE_NEEDS,
        style=PlotStyle("#0072B2", "tab:blue"),
        summary="constant impedance along u (eq. 4)",
    ),
    ControllerSpec(
        name="SEA",
        params_key="sea",
        factory=lambda stack: SeaController(stack.robot, stack.sea),
        needs=_BASE_NEEDS,
        uses=("orthogonal_damping",),
        style=PlotStyle("#E69F00", "tab:orange"),
        summary="energy- and power-limited impedance control of [14]",
    ),
    ControllerSpec(
        name="SSM",
        params_key="ssm",
        factory=_ssm,
        needs=_BASE_NEEDS,
        uses=("path_time_scaling",),
        style=PlotStyle("#56B4E9", "tab:purple", "--"),
        default_on_arm=False,
        summary="ISO/TS 15066 speed and separation monitoring",
    ),
    ControllerSpec(
        name="PFL",
        params_key="pfl",
        factory=lambda stack: PflController(stack.robot, stack.ic, stack.pfl, stack.body_regions),
        needs=(*_BASE_NEEDS, "body_regions"),
        style=PlotStyle("#D55E00", "tab:red", "-."),
        default_on_arm=False,
        summary="ISO/TS 15066 power and force limiting speed cap (IC's gains)",
    ),
    ControllerSpec(
        name="MSEA",
        params_key="msea",
        factory=lambda stack: MseaController(stack.robot, stack.msea, keep_out_flags(stack)),
        needs=_BASE_NEEDS,
        uses=("neighbour_guard", "kinetic_guard"),
        style=PlotStyle("#009E73", "tab:green"),
        summary="the paper's multi-stage energy-aware controller",
    ),
)

#: The names the claims and figures compare (``CONTROLLERS``' own names).
IC, SEA, SSM, PFL, MSEA = (spec.name for spec in CONTROLLERS)

#: Every controller name, in table order.
CONTROLLER_NAMES = tuple(spec.name for spec in CONTROLLERS)

#: What the 1-DOF slider offers: no body regions (its obstacle is a bare
#: body), no path to time-scale (SSM's governor scales the reference along u).
SLIDER_OFFERS = ("axis", "perception", "force_sensor")
#: What the 7-DOF arm scene offers: everything.
ARM_OFFERS = SCENE_OFFERS

_extra: dict[str, ControllerSpec] = {}


def controller_specs() -> tuple[ControllerSpec, ...]:
    """The table, plus any spec added with :func:`registered`."""
    return CONTROLLERS + tuple(_extra.values())


def controller_spec(name: str) -> ControllerSpec:
    """The spec named ``name``; ValueError naming the choices otherwise."""
    specs = {spec.name: spec for spec in controller_specs()}
    require_choice("controller", name, tuple(specs))
    return specs[name]


def names_for(offers: tuple[str, ...], specs: tuple[ControllerSpec, ...] | None = None):
    """The names of the controllers whose needs ``offers`` covers, in table order."""
    specs = CONTROLLERS if specs is None else specs
    return tuple(spec.name for spec in specs if set(spec.needs) <= set(offers))


def make_controller(name: str, stack):
    """The core controller named ``name``, built from ``stack`` (a StackConfig)."""
    return controller_spec(name).factory(stack)


def colors() -> dict[str, str]:
    """Name -> paper-figure colour."""
    return {spec.name: spec.style.color for spec in CONTROLLERS}


def tab_colors() -> dict[str, str]:
    """Name -> campaign/arm-figure colour."""
    return {spec.name: spec.style.tab_color for spec in CONTROLLERS}


def linestyles() -> dict[str, str]:
    """Name -> line style."""
    return {spec.name: spec.style.linestyle for spec in CONTROLLERS}


@contextlib.contextmanager
def registered(spec: ControllerSpec):
    """Adds ``spec`` to the table for the ``with`` block (tests, experiments).

    The scenes' builders and ``StackConfig.make_controller`` then build it by
    name; the lists derived at import (CLI choices, defaults) do not change.
    """
    if spec.name in (known.name for known in controller_specs()):
        raise ValueError(f"controller {spec.name!r} is already in the table")
    _extra[spec.name] = spec
    try:
        yield spec
    finally:
        del _extra[spec.name]
