"""BubbleVisualizer: draws the safety bubbles, the stage and the energies in Meshcat.

Scene paths (``prefix`` defaults to ``/msea``; all are stable API, tests and
replays look them up; ``bubble_visualizer_paths(prefix)`` lists them):

- ``{prefix}/robot_bubble``: robot braking bubble, spans [p_R, p_R + d_R u]
  along the contact normal u from the robot's witness point p_R (on the
  1-DOF slider u = +x: [x_R, x_R + d_R]).
- ``{prefix}/robot_bubble/stage_N``: one coloured copy per stage, N = 0 (no
  stages, grey-blue), 1 (green, Stage I), 2 (yellow, II), 3 (red, III);
  exactly one is visible while the bubble is shown.
- ``{prefix}/obstacle_bubble`` and ``.../stage_N``: obstacle bubble, spans
  [p_O - d_O u, p_O] from the obstacle's witness point p_O, coloured like
  the robot bubble.
- ``{prefix}/energy_bar``: bar of length ``bar_height_m * E_tot / E_ref``
  along ``bar_axis`` (up, or to the right); ``{prefix}/energy_limit``: static
  plate at the length of E_ref.
- ``{prefix}/tank_bar``: bar of length ``bar_height_m * H / H_ref``;
  ``{prefix}/tank_limit``: static plate at the length of H_ref.
- ``{prefix}/force_arrow`` (with ``shaft`` and ``head``): arrow starting
  ``arrow_height_m`` above p_R, pointing along sign(F_I) u, shaft length
  ``force_scale_m_per_N |F_I|``.
- ``{prefix}/legend`` (when ``legend_origin_m`` is set): a text plane saying
  what every colour, bar and the arrow mean; ``{prefix}/energy_label`` and
  ``{prefix}/tank_label`` (when the labels are set): text planes beside the
  bars. Text is drawn by ``msea_drake.systems.meshcat_text`` (textured glTF),
  so it is part of a replay too.

Recording. Drake 1.51's Meshcat animation (three.js AnimationMixer) replays
``position``, ``quaternion``, ``scale`` and ``visible``, but *not* ``color``:
a ``SetProperty(path, "color", rgba, time)`` is stored in the recording as a
``.color`` track that three.js cannot bind ("PropertyBinding: Trying to update
property for track: .color but it wasn't found"), so a replay would show only
the last colour. Measured in headless Chromium with ``tests/browser.py``. Hence
each bubble has one child per stage colour and the stage toggles ``visible``;
sizes use the ``scale`` property on a node whose transform is never set with
``SetTransform`` (a live ``SetTransform`` decomposes the matrix and would reset
the node's scale to 1).

Every value drawn comes from the input ports of the Context being published;
Two ways to place the bubbles: along the contact direction from the range
sensor's witness points and normal (``robot_witness_W``, ``obstacle_witness_W``,
``contact_normal_W``, N rows each, the row of ``critical_obstacle``), which
works for any scene (``add_bubble_visualizer`` wires them); or, when those
ports are unconnected, along world x from the scalar positions
``robot_position_m`` and ``obstacle_position_m`` (the 1-DOF slider only).

the system has no Python state that changes during a simulation (the only
attributes are construction-time constants), so one instance can serve
several simulations. Geometry is (re)created by the initialization event (and
by a forced publish when it is missing), so ``Meshcat.Delete()`` between runs is
harmless. Each publish makes 23 ``SetProperty`` calls (about 2 us each); a
whole publish measured 66 us live and 106 us while recording (drake 1.51), and
the recording grows a ``StaticHtml`` by about 55 KB per simulated second.
"""

import dataclasses
import math

from pydrake.geometry import (
    Box,
    Cylinder,
    Ellipsoid,
    Meshcat,
    MeshcatCone,
    MeshcatVisualizerParams,
    Rgba,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import EventStatus, LeafSystem

from msea_drake.core.fsm import Stage
from msea_drake.core.validation import (
    require_choice,
    require_finite,
    require_in_range,
    require_int_at_least,
    require_non_negative,
    require_positive,
)
from msea_drake.systems.meshcat_text import image_plane, label_png, legend_png

#: Display colours (r, g, b) per stage index; 0 = "no stages" (IC, SEA).
STAGE_COLORS_RGB = {
    0: (0.45, 0.55, 0.80),  # grey-blue: controller without stages
    int(Stage.FREE_MOTION): (0.10, 0.80, 0.20),  # green, Stage I
    int(Stage.COLLISION_EXPECTED): (1.00, 0.85, 0.10),  # yellow, Stage II
    int(Stage.AT_CONTACT): (0.90, 0.10, 0.10),  # red, Stage III
}
STAGE_INDICES = tuple(sorted(STAGE_COLORS_RGB))

ROBOT_BUBBLE = "robot_bubble"
OBSTACLE_BUBBLE = "obstacle_bubble"
ENERGY_BAR = "energy_bar"
ENERGY_LIMIT = "energy_limit"
TANK_BAR = "tank_bar"
TANK_LIMIT = "tank_limit"
FORCE_ARROW = "force_arrow"
LEGEND = "legend"
ENERGY_LABEL = "energy_label"
TANK_LABEL = "tank_label"
ELEMENT_NAMES = (
    ROBOT_BUBBLE,
    OBSTACLE_BUBBLE,
    ENERGY_BAR,
    ENERGY_LIMIT,
    TANK_BAR,
    TANK_LIMIT,
    FORCE_ARROW,
)
TEXT_NAMES = (LEGEND, ENERGY_LABEL, TANK_LABEL)
BUBBLE_SHAPES = ("ellipsoid", "box")
BAR_AXES = ("z", "x")

ENERGY_BAR_RGBA = (0.55, 0.30, 0.85, 0.9)
TANK_BAR_RGBA = (0.10, 0.65, 0.80, 0.9)
LIMIT_PLATE_RGBA = (0.15, 0.15, 0.15, 0.8)
FORCE_ARROW_RGBA = (0.05, 0.05, 0.05, 1.0)  # near black: the obstacle cube is orange

#: Sizes below this are drawn at this size: a zero scale makes three.js's
#: normal matrix singular.
_MIN_DRAWN_SIZE_M = 1e-4
# Quaternions (x, y, z, w), three.js order, turning the arrow's local +z axis
# onto world +x (rotation +90 deg about y) or world -x (-90 deg about y).
_HALF_SQRT2 = math.sqrt(0.5)
_ARROW_TO_POSITIVE_X = [0.0, _HALF_SQRT2, 0.0, _HALF_SQRT2]
_ARROW_TO_NEGATIVE_X = [0.0, -_HALF_SQRT2, 0.0, _HALF_SQRT2]
#: Below this norm a contact normal is unusable (coincident witness points).
_MIN_NORMAL_NORM = 1e-9


def quaternion_from_axis_to(axis: tuple, direction) -> list[float] | None:
    """The shortest rotation taking a unit ``axis`` onto ``direction``.

    Args:
        axis: a unit vector (x, y, z) of the drawn shape's local frame.
        direction: any 3-vector in world; it is normalised.

    Returns:
        The quaternion [x, y, z, w] (three.js order), or None when
        ``direction`` is not finite or (nearly) zero.
    """
    dx, dy, dz = (float(v) for v in direction)
    norm = math.sqrt(dx * dx + dy * dy + dz * dz)
    if not (math.isfinite(norm) and norm > _MIN_NORMAL_NORM):
        return None
    dx, dy, dz = dx / norm, dy / norm, dz / norm
    ax, ay, az = axis
    dot = ax * dx + ay * dy + az * dz
    if dot < -1.0 + 1e-12:
        # Opposite: half a turn about any axis orthogonal to ``axis``.
        ox, oy, oz = (0.0, 0.0, 1.0) if abs(az) < 0.9 else (1.0, 0.0, 0.0)
        cx, cy, cz = ay * oz - az * oy, az * ox - ax * oz, ax * oy - ay * ox
        c_norm = math.sqrt(cx * cx + cy * cy + cz * cz)
        return [cx / c_norm, cy / c_norm, cz / c_norm, 0.0]
    cx, cy, cz = ay * dz - az * dy, az * dx - ax * dz, ax * dy - ay * dx
    w = 1.0 + dot
    q_norm = math.sqrt(cx * cx + cy * cy + cz * cz + w * w)
    return [cx / q_norm, cy / q_norm, cz / q_norm, w / q_norm]


def bubble_visualizer_paths(prefix: str = "/msea", text_names=()) -> list[str]:
    """Returns every Meshcat path a BubbleVisualizer with this prefix creates.

    For existence checks in tests of diagrams that do not expose the system
    (e.g. a replay ``StaticHtml``): see the table in the module docstring.

    Args:
        prefix: ``BubbleVisualizerParams.prefix``.
        text_names: the text planes it draws (some of ``TEXT_NAMES``; see
            ``BubbleVisualizerParams.text_names``).
    """
    root = prefix.rstrip("/")
    paths = [f"{root}/{name}" for name in text_names]
    for name in ELEMENT_NAMES:
        paths.append(f"{root}/{name}")
        if name in (ROBOT_BUBBLE, OBSTACLE_BUBBLE):
            paths.extend(f"{root}/{name}/{stage_child_name(i)}" for i in STAGE_INDICES)
    paths.extend([f"{root}/{FORCE_ARROW}/shaft", f"{root}/{FORCE_ARROW}/head"])
    return paths


def stage_child_name(stage_index: int) -> str:
    """Returns the child name (``"stage_N"``) of a bubble's copy for a stage.

    Args:
        stage_index: 0 (no stages), 1, 2 or 3.
    """
    return f"stage_{int(stage_index)}"


def stage_index_from_input(stage_value: float) -> int:
    """Maps the ``stage`` input to a colour index 0..3.

    Args:
        stage_value: 1.0, 2.0 or 3.0 for Stages I-III (rounded to the nearest
            integer); anything else, NaN included, means "no stages" (0).

    Returns:
        The stage index used for the colour.
    """
    if not math.isfinite(stage_value):
        return 0
    index = round(stage_value)
    return index if index in STAGE_COLORS_RGB else 0


@dataclasses.dataclass(frozen=True)
class BubbleVisualizerParams:
    """Appearance and placement of the bubble visualisation.

    Attributes:
        publish_period_s: > 0, period of the drawing event (s). Keep it equal
            to the MeshcatVisualizer's ``publish_period`` (default 1/64 s) so
            that every publish lands on its own recording frame (the recording
            runs at 1 / publish_period frames per second).
        prefix: Meshcat path under which everything is drawn (starts with /).
        robot_surface_offset_m: added to the ``robot_position_m`` input to get
            the robot's contact surface x_R (m); 0 when the input already is
            the surface.
        obstacle_surface_offset_m: added to ``obstacle_position_m`` to get the
            obstacle's contact surface x_O (m).
        axis_y_m: world y of the 1-DOF axis along which the bubbles lie (m),
            without the witness-point inputs.
        axis_z_m: world z of that axis (m), without the witness-point inputs.
        bubble_radius_m: > 0, half-width of the bubbles in y and z (m).
        bubble_alpha: opacity of the bubbles, in (0, 1].
        bubble_shape: ``"ellipsoid"`` (tips at the span ends) or ``"box"``.
        max_bubble_length_m: > 0, longer bubbles are drawn at this length (m)
            so a fault cannot fill the view.
        energy_reference_J: > 0, E_ref: the energy bar is ``bar_height_m``
            tall at E_tot = E_ref (e.g. E_max); a plate marks that height.
        tank_reference_J: > 0, H_ref: same for the tank bar (e.g. H(0)).
        bar_height_m: > 0, bar length at the reference value (m).
        bar_width_m: > 0, bar width (m).
        bar_axis: ``"z"`` (bars grow upwards) or ``"x"`` (bars grow to the
            right, seen face-on from the default -y side, so a reader
            compares lengths without perspective).
        max_bar_ratio: >= 1, bars are clipped at this multiple of the
            reference so a runaway energy stays on screen.
        indicator_origin_m: world (x, y, z) of the energy bar's foot (m); the
            tank bar stands ``3 * bar_width_m`` further along x (``"z"``
            bars) or below it (``"x"`` bars).
        energy_label: text beside the energy bar (matplotlib mathtext); ""
            for none.
        tank_label: text beside the tank bar; "" for none.
        label_width_m: > 0, width of those labels (m); they end just before
            the bar's foot.
        energy_reference_label: name of E_ref in the legend (mathtext).
        tank_reference_label: name of H_ref in the legend (mathtext).
        legend_origin_m: world (x, y, z) of the legend's lower-left corner
            (m), or None for no legend.
        legend_width_m: > 0, legend width (m).
        legend_row_height_m: > 0, height of one legend row (m); the text is
            about 45 % of it.
        force_scale_m_per_N: > 0, arrow shaft length per newton of |F_I|.
        max_arrow_length_m: > 0, the shaft is clipped at this length (m).
        arrow_radius_m: > 0, shaft radius (m); the head is 2.5x wider.
        arrow_height_m: world-z offset of the arrow above the axis (m), so it
            is not hidden inside the bubbles.
        min_force_N: >= 0, the arrow is hidden while |F_I| <= min_force_N.
    """

    publish_period_s: float = MeshcatVisualizerParams().publish_period
    prefix: str = "/msea"
    robot_surface_offset_m: float = 0.0
    obstacle_surface_offset_m: float = 0.0
    axis_y_m: float = 0.0
    axis_z_m: float = 0.0
    bubble_radius_m: float = 0.12
    bubble_alpha: float = 0.35
    bubble_shape: str = "ellipsoid"
    max_bubble_length_m: float = 10.0
    energy_reference_J: float = 10.0
    tank_reference_J: float = 12.5
    bar_height_m: float = 0.5
    bar_width_m: float = 0.05
    bar_axis: str = "z"
    max_bar_ratio: float = 2.0
    indicator_origin_m: tuple[float, float, float] = (-2.5, 0.0, 0.0)
    energy_label: str = ""
    tank_label: str = ""
    label_width_m: float = 1.2
    energy_reference_label: str = "E_{ref}"
    tank_reference_label: str = "H_{ref}"
    legend_origin_m: tuple[float, float, float] | None = None
    legend_width_m: float = 6.0
    legend_row_height_m: float = 0.3
    force_scale_m_per_N: float = 0.005
    max_arrow_length_m: float = 1.5
    arrow_radius_m: float = 0.012
    arrow_height_m: float = 0.25
    min_force_N: float = 1e-3

    def __post_init__(self):
        require_in_range("publish_period_s", self.publish_period_s, 0.0, 10.0, low_inclusive=False)
        if not isinstance(self.prefix, str) or not self.prefix.startswith("/"):
            raise ValueError(
                f"prefix = {self.prefix!r} is not allowed: it must be a Meshcat path "
                "starting with '/'"
            )
        for name in (
            "robot_surface_offset_m",
            "obstacle_surface_offset_m",
            "axis_y_m",
            "axis_z_m",
            "arrow_height_m",
        ):
            require_finite(name, getattr(self, name))
        for name in (
            "bubble_radius_m",
            "max_bubble_length_m",
            "energy_reference_J",
            "tank_reference_J",
            "bar_height_m",
            "bar_width_m",
            "force_scale_m_per_N",
            "max_arrow_length_m",
            "arrow_radius_m",
            "label_width_m",
            "legend_width_m",
            "legend_row_height_m",
        ):
            require_positive(name, getattr(self, name))
        require_choice("bar_axis", self.bar_axis, BAR_AXES)
        require_in_range("bubble_alpha", self.bubble_alpha, 0.0, 1.0, low_inclusive=False)
        require_choice("bubble_shape", self.bubble_shape, BUBBLE_SHAPES)
        require_in_range("max_bar_ratio", self.max_bar_ratio, 1.0, math.inf)
        require_non_negative("min_force_N", self.min_force_N)
        if len(self.indicator_origin_m) != 3:
            raise ValueError(
                f"indicator_origin_m = {self.indicator_origin_m!r} is not allowed: "
                "it must have 3 entries (x, y, z) in m"
            )
        for axis, value in zip("xyz", self.indicator_origin_m, strict=True):
            require_finite(f"indicator_origin_m[{axis}]", value)
        if self.legend_origin_m is not None:
            if len(self.legend_origin_m) != 3:
                raise ValueError(
                    f"legend_origin_m = {self.legend_origin_m!r} is not allowed: "
                    "it must be None or have 3 entries (x, y, z) in m"
                )
            for axis, value in zip("xyz", self.legend_origin_m, strict=True):
                require_finite(f"legend_origin_m[{axis}]", value)

    @property
    def text_names(self) -> tuple[str, ...]:
        """The text planes drawn with these parameters (some of ``TEXT_NAMES``)."""
        names = []
        if self.legend_origin_m is not None:
            names.append(LEGEND)
        if self.energy_label:
            names.append(ENERGY_LABEL)
        if self.tank_label:
            names.append(TANK_LABEL)
        return tuple(names)


class BubbleVisualizer(LeafSystem):
    """Publishes the safety bubbles of eq. (7), the stage and the energies to Meshcat.

    The robot bubble is the braking distance d_R of eqs. (8)-(9) laid out
    along the contact normal u from the robot's closest point,
    [p_R, p_R + d_R u]; the obstacle bubble is d_O of eq. (10) laid out from
    the obstacle's closest point towards the robot, [p_O - d_O u, p_O]. When
    the perceived distance dbar equals the true gap |p_O - p_R|, the safety
    metric d of eq. (7) is the gap between the two bubbles (negative when
    they overlap). On the 1-DOF slider u = +x, p_R = x_R and p_O = x_O.
    Both bubbles take the stage colour (green I, yellow II, red III; grey-blue
    without stages). The energy bar shows E_tot (eqs. 12 and 20) against
    E_ref, the tank bar the tank energy H = s^2 / 2 (defined with eq. 23)
    against H_ref,
    and the arrow the interaction force F_I of eq. (2).

    Every input port is optional: an unconnected port hides what it draws
    (robot bubble and arrow without ``robot_position_m``, obstacle bubble
    without ``obstacle_position_m``, a bar without its energy, the arrow
    without ``interaction_force_N``); an unconnected ``braking_distance_m`` /
    ``obstacle_bubble_m`` is a zero-length bubble and an unconnected
    ``stage`` means "no stages". Non-finite inputs degrade the same way (never
    a NaN sent to the browser): NaN position or energy hides the element, NaN
    or negative bubble length draws zero length, NaN stage is "no stages".

    Input ports (size 1 unless stated):
        robot_witness_W: per obstacle the robot's closest point p_R in world
            (m, size 3 N, the RangeSensor's port of that name).
        obstacle_witness_W: per obstacle its closest point p_O (m, size 3 N).
        contact_normal_W: per obstacle u, from the robot towards the obstacle
            (size 3 N); a non-finite or zero u falls back to p_O - p_R.
        critical_obstacle: the row drawn (the StageFsm's port of that name);
            unconnected or invalid: row 0.
        robot_position_m: without ``robot_witness_W``: robot position (m) on
            world x, + ``robot_surface_offset_m`` = x_R, the robot's contact
            surface.
        obstacle_position_m: without ``obstacle_witness_W``: obstacle
            position (m), + ``obstacle_surface_offset_m`` = x_O, the
            obstacle's contact surface.
        braking_distance_m: d_R >= 0 (m), eqs. (8)-(9).
        obstacle_bubble_m: d_O >= 0 (m), eq. (10).
        stage: 1.0, 2.0, 3.0 = Stage I, II, III; 0.0 = no stages.
        tank_energy_J: H (J).
        total_energy_J: E_tot (J).
        interaction_force_N: F_I (N) on the robot along u (+x without the
            witness inputs); the arrow points along sign(F_I) u.

    No output ports. Meshcat side effects only, in a periodic publish event
    (``publish_period_s``), a forced publish event and an initialization
    publish event; every Meshcat call passes ``time_in_recording =
    context.get_time()`` so the drawing is part of a Meshcat recording.
    """

    def __init__(
        self,
        meshcat: Meshcat,
        params: BubbleVisualizerParams | None = None,
        *,
        num_obstacles: int = 1,
    ):
        """Creates the visualizer.

        Args:
            meshcat: the Meshcat instance to draw in (kept alive by this
                system).
            params: appearance and placement; default ``BubbleVisualizerParams()``.
            num_obstacles: N >= 1, rows of the witness-point and normal
                inputs.

        Raises:
            ValueError: if ``params`` is not a BubbleVisualizerParams or
                ``num_obstacles`` < 1.
        """
        super().__init__()
        self._num_obstacles = require_int_at_least("num_obstacles", num_obstacles, 1)
        if params is None:
            params = BubbleVisualizerParams()
        if not isinstance(params, BubbleVisualizerParams):
            raise ValueError(
                f"params = {params!r} is not allowed: it must be a BubbleVisualizerParams"
            )
        self._meshcat = meshcat
        self._params = params
        prefix = params.prefix.rstrip("/")
        self._paths = {name: f"{prefix}/{name}" for name in ELEMENT_NAMES + TEXT_NAMES}
        self._stage_child_paths = {
            bubble: [f"{self._paths[bubble]}/{stage_child_name(i)}" for i in STAGE_INDICES]
            for bubble in (ROBOT_BUBBLE, OBSTACLE_BUBBLE)
        }
        x0, y0, z0 = (float(v) for v in params.indicator_origin_m)
        self._energy_bar_foot = [x0, y0, z0]
        if params.bar_axis == "z":
            self._tank_bar_foot = [x0 + 3.0 * params.bar_width_m, y0, z0]
        else:
            self._tank_bar_foot = [x0, y0, z0 - 3.0 * params.bar_width_m]
        self._arrow_shaft_path = f"{self._paths[FORCE_ARROW]}/shaft"
        self._arrow_head_path = f"{self._paths[FORCE_ARROW]}/head"
        self._arrow_head_length_m = 6.0 * params.arrow_radius_m

        self._robot_port = self.DeclareVectorInputPort("robot_position_m", 1)
        self._obstacle_port = self.DeclareVectorInputPort("obstacle_position_m", 1)
        self._braking_port = self.DeclareVectorInputPort("braking_distance_m", 1)
        self._obstacle_bubble_port = self.DeclareVectorInputPort("obstacle_bubble_m", 1)
        self._stage_port = self.DeclareVectorInputPort("stage", 1)
        self._tank_port = self.DeclareVectorInputPort("tank_energy_J", 1)
        self._energy_port = self.DeclareVectorInputPort("total_energy_J", 1)
        self._force_port = self.DeclareVectorInputPort("interaction_force_N", 1)
        count = self._num_obstacles
        self._robot_witness_port = self.DeclareVectorInputPort("robot_witness_W", 3 * count)
        self._obstacle_witness_port = self.DeclareVectorInputPort("obstacle_witness_W", 3 * count)
        self._normal_port = self.DeclareVectorInputPort("contact_normal_W", 3 * count)
        self._critical_port = self.DeclareVectorInputPort("critical_obstacle", 1)

        self.DeclareInitializationPublishEvent(self._on_initialize)
        self.DeclarePeriodicPublishEvent(params.publish_period_s, 0.0, self._on_periodic)
        self.DeclareForcedPublishEvent(self._on_forced)

    # ------------------------------------------------------------------ API

    @property
    def params(self) -> BubbleVisualizerParams:
        """The construction parameters."""
        return self._params

    @property
    def num_obstacles(self) -> int:
        """N, the rows of the witness-point and normal inputs."""
        return self._num_obstacles

    def path(self, name: str) -> str:
        """Returns the Meshcat path of an element.

        Args:
            name: one of ``robot_bubble``, ``obstacle_bubble``, ``energy_bar``,
                ``energy_limit``, ``tank_bar``, ``tank_limit``, ``force_arrow``,
                ``legend``, ``energy_label``, ``tank_label``.
        """
        require_choice("name", name, tuple(self._paths))
        return self._paths[name]

    def scene_paths(self) -> list[str]:
        """Returns every Meshcat path this system creates (for existence tests)."""
        return bubble_visualizer_paths(self._params.prefix, self._params.text_names)

    def create_geometry(self) -> None:
        """(Re)creates all Meshcat objects; idempotent, not recorded (static)."""
        p = self._params
        meshcat = self._meshcat
        radius = p.bubble_radius_m
        for bubble in (ROBOT_BUBBLE, OBSTACLE_BUBBLE):
            for stage_index, child in zip(
                STAGE_INDICES, self._stage_child_paths[bubble], strict=True
            ):
                # Unit length along x; the parent's x scale is the span length.
                shape = (
                    Ellipsoid(0.5, radius, radius)
                    if p.bubble_shape == "ellipsoid"
                    else Box(1.0, 2.0 * radius, 2.0 * radius)
                )
                meshcat.SetObject(
                    child, shape, Rgba(*STAGE_COLORS_RGB[stage_index], p.bubble_alpha)
                )
        width = p.bar_width_m
        along = 2 if p.bar_axis == "z" else 0  # index of the growth axis
        for bar, limit, foot, rgba in (
            (ENERGY_BAR, ENERGY_LIMIT, self._energy_bar_foot, ENERGY_BAR_RGBA),
            (TANK_BAR, TANK_LIMIT, self._tank_bar_foot, TANK_BAR_RGBA),
        ):
            # A unit-length box starting at the bar node's origin; the node's
            # scale along the growth axis is the bar length.
            body = f"{self._paths[bar]}/body"
            size = [width, width, width]
            size[along] = 1.0
            centre = [0.0, 0.0, 0.0]
            centre[along] = 0.5
            meshcat.SetObject(body, Box(*size), Rgba(*rgba))
            meshcat.SetTransform(body, RigidTransform(centre))
            meshcat.SetProperty(self._paths[bar], "position", list(foot))
            plate = [2.0 * width, 2.0 * width, 2.0 * width]
            plate[along] = 0.1 * width
            meshcat.SetObject(self._paths[limit], Box(*plate), Rgba(*LIMIT_PLATE_RGBA))
            plate_position = list(foot)
            plate_position[along] += p.bar_height_m
            meshcat.SetTransform(self._paths[limit], RigidTransform(plate_position))
        for name, text, foot in (
            (ENERGY_LABEL, p.energy_label, self._energy_bar_foot),
            (TANK_LABEL, p.tank_label, self._tank_bar_foot),
        ):
            if text:
                self._set_text_plane(name, label_png(text, p.label_width_m, 3.0 * width), foot)
        if p.legend_origin_m is not None:
            shape, _ = image_plane(
                legend_png(self.legend_rows(), p.legend_width_m, p.legend_row_height_m),
                p.legend_width_m,
                LEGEND,
            )
            meshcat.SetObject(self._paths[LEGEND], shape, Rgba(1.0, 1.0, 1.0, 1.0))
            meshcat.SetTransform(self._paths[LEGEND], RigidTransform(list(p.legend_origin_m)))
        # Arrow along its local +z: a unit shaft scaled in z, then a cone head
        # whose apex points along +z (MeshcatCone opens along +z from its apex,
        # so it is flipped about x and lifted by its length).
        arrow_rgba = Rgba(*FORCE_ARROW_RGBA)
        shaft_body = f"{self._arrow_shaft_path}/body"
        meshcat.SetObject(shaft_body, Cylinder(p.arrow_radius_m, 1.0), arrow_rgba)
        meshcat.SetTransform(shaft_body, RigidTransform([0.0, 0.0, 0.5]))
        head_body = f"{self._arrow_head_path}/body"
        head_radius = 2.5 * p.arrow_radius_m
        meshcat.SetObject(
            head_body,
            MeshcatCone(self._arrow_head_length_m, head_radius, head_radius),
            arrow_rgba,
        )
        meshcat.SetTransform(
            head_body,
            RigidTransform(RollPitchYaw(math.pi, 0.0, 0.0), [0.0, 0.0, self._arrow_head_length_m]),
        )

    def legend_rows(self) -> tuple:
        """The legend's rows: (kind, rgb, text) entries for ``meshcat_text.legend_png``."""
        p = self._params
        stage_names = {0: "no stages (IC, SEA)", 1: "Stage I", 2: "Stage II", 3: "Stage III"}
        bubbles = tuple(
            ("swatch", STAGE_COLORS_RGB[index], stage_names[index]) for index in (1, 2, 3, 0)
        )
        newtons_per_m = 1.0 / p.force_scale_m_per_N
        return (
            (
                (
                    "title",
                    (0.0, 0.0, 0.0),
                    "bubbles by stage: robot braking distance $d_R$, obstacle bubble $d_O$",
                ),
            ),
            bubbles,
            (
                (
                    "bar",
                    ENERGY_BAR_RGBA[:3],
                    f"$E_{{tot}}$ (plate ${p.energy_reference_label}$ = "
                    f"{p.energy_reference_J:g} J)",
                ),
                (
                    "bar",
                    TANK_BAR_RGBA[:3],
                    f"tank $H$ (plate ${p.tank_reference_label}$ = {p.tank_reference_J:g} J)",
                ),
            ),
            (
                (
                    "arrow",
                    FORCE_ARROW_RGBA[:3],
                    f"interaction force $F_I$ on the robot: 1 m = {newtons_per_m:g} N",
                ),
            ),
        )

    def _set_text_plane(self, name: str, png: bytes, bar_foot) -> None:
        """A label plane ending just before a bar's foot, centred on the bar."""
        p = self._params
        shape, height_m = image_plane(png, p.label_width_m, name)
        x_m = bar_foot[0] - p.label_width_m - 0.1
        if p.bar_axis == "z":
            x_m = bar_foot[0] - 0.5 * p.label_width_m
            z_m = bar_foot[2] - height_m - 0.05
        else:
            z_m = bar_foot[2] - 0.5 * height_m
        self._meshcat.SetObject(self._paths[name], shape, Rgba(1.0, 1.0, 1.0, 1.0))
        self._meshcat.SetTransform(self._paths[name], RigidTransform([x_m, bar_foot[1], z_m]))

    def draw(self, context) -> None:
        """Sends the current state of ``context`` to Meshcat (and its recording)."""
        p = self._params
        time_s = context.get_time()
        braking_m = _length_or_zero(self._value(self._braking_port, context, 0.0))
        obstacle_bubble_m = _length_or_zero(self._value(self._obstacle_bubble_port, context, 0.0))
        stage_index = stage_index_from_input(self._value(self._stage_port, context, 0.0))
        robot_W, obstacle_W, u_W = self._contact_geometry(context)
        if u_W is None:
            # Along world x (the 1-DOF slider without the witness inputs).
            robot_x = self._value(self._robot_port, context, math.nan)
            obstacle_x = self._value(self._obstacle_port, context, math.nan)
            robot_W = (robot_x + p.robot_surface_offset_m, p.axis_y_m, p.axis_z_m)
            obstacle_W = (obstacle_x + p.obstacle_surface_offset_m, p.axis_y_m, p.axis_z_m)
            u_W, turn = (1.0, 0.0, 0.0), None
        else:
            turn = quaternion_from_axis_to((1.0, 0.0, 0.0), u_W)

        self._draw_bubble(ROBOT_BUBBLE, robot_W, u_W, braking_m, turn, stage_index, time_s)
        self._draw_bubble(
            OBSTACLE_BUBBLE, obstacle_W, u_W, -obstacle_bubble_m, turn, stage_index, time_s
        )
        self._draw_bar(
            ENERGY_BAR,
            self._value(self._energy_port, context, math.nan),
            p.energy_reference_J,
            time_s,
        )
        self._draw_bar(
            TANK_BAR, self._value(self._tank_port, context, math.nan), p.tank_reference_J, time_s
        )
        self._draw_arrow(robot_W, u_W, self._value(self._force_port, context, math.nan), time_s)

    def _contact_geometry(self, context):
        """(p_R, p_O, u) of the critical obstacle, or (None, None, None).

        None when the witness inputs are unconnected (draw along x). A
        non-finite witness point gives non-finite coordinates (its element is
        hidden); an unusable normal is replaced by p_O - p_R, and by +x when
        that is unusable too.
        """
        if not (
            self._robot_witness_port.HasValue(context)
            and self._obstacle_witness_port.HasValue(context)
        ):
            return None, None, None
        row = 0
        if self._critical_port.HasValue(context):
            critical = float(self._critical_port.Eval(context)[0])
            if 0 <= critical < self._num_obstacles:
                row = int(critical)
        start = 3 * row
        robot_W = self._robot_witness_port.Eval(context)[start : start + 3].tolist()
        obstacle_W = self._obstacle_witness_port.Eval(context)[start : start + 3].tolist()
        candidates = []
        if self._normal_port.HasValue(context):
            candidates.append(self._normal_port.Eval(context)[start : start + 3].tolist())
        candidates.append([b - a for a, b in zip(robot_W, obstacle_W, strict=True)])
        for u_W in candidates:
            norm = math.sqrt(sum(v * v for v in u_W))
            if math.isfinite(norm) and norm > _MIN_NORMAL_NORM:
                return robot_W, obstacle_W, tuple(v / norm for v in u_W)
        return robot_W, obstacle_W, (1.0, 0.0, 0.0)

    # ------------------------------------------------------------- internals

    @staticmethod
    def _value(port, context, missing: float) -> float:
        if not port.HasValue(context):
            return missing
        return float(port.Eval(context)[0])

    def _draw_bubble(
        self,
        bubble: str,
        origin_W,
        u_W,
        length_m: float,
        turn,
        stage_index: int,
        time_s: float,
    ) -> None:
        """A bubble from ``origin_W`` over ``length_m`` along u (negative: against u)."""
        meshcat = self._meshcat
        path = self._paths[bubble]
        shown = all(math.isfinite(v) for v in origin_W)
        meshcat.SetProperty(path, "visible", shown, time_s)
        if shown:
            p = self._params
            drawn_m = min(max(abs(length_m), _MIN_DRAWN_SIZE_M), p.max_bubble_length_m)
            half_m = math.copysign(0.5 * drawn_m, length_m)
            centre = [o + half_m * u for o, u in zip(origin_W, u_W, strict=True)]
            meshcat.SetProperty(path, "position", centre, time_s)
            if turn is not None:
                # The shape's local x (its length) along u; the scale acts
                # in the local frame.
                meshcat.SetProperty(path, "quaternion", turn, time_s)
            meshcat.SetProperty(path, "scale", [drawn_m, 1.0, 1.0], time_s)
        else:
            stage_index = -1  # hide every coloured copy as well
        for index, child in zip(STAGE_INDICES, self._stage_child_paths[bubble], strict=True):
            meshcat.SetProperty(child, "visible", index == stage_index, time_s)

    def _draw_bar(self, bar: str, value: float, reference: float, time_s: float) -> None:
        p = self._params
        path = self._paths[bar]
        shown = math.isfinite(value)
        self._meshcat.SetProperty(path, "visible", shown, time_s)
        if shown:
            ratio = min(max(value / reference, 0.0), p.max_bar_ratio)
            length_m = max(ratio * p.bar_height_m, _MIN_DRAWN_SIZE_M)
            scale = [1.0, 1.0, length_m] if p.bar_axis == "z" else [length_m, 1.0, 1.0]
            self._meshcat.SetProperty(path, "scale", scale, time_s)

    def _draw_arrow(self, robot_W, u_W, force_N: float, time_s: float) -> None:
        p = self._params
        meshcat = self._meshcat
        path = self._paths[FORCE_ARROW]
        shown = (
            all(math.isfinite(v) for v in robot_W)
            and math.isfinite(force_N)
            and abs(force_N) > p.min_force_N
        )
        meshcat.SetProperty(path, "visible", shown, time_s)
        if not shown:
            return
        shaft_m = max(
            min(abs(force_N) * p.force_scale_m_per_N, p.max_arrow_length_m), _MIN_DRAWN_SIZE_M
        )
        x_m, y_m, z_m = robot_W
        meshcat.SetProperty(path, "position", [x_m, y_m, z_m + p.arrow_height_m], time_s)
        if u_W == (1.0, 0.0, 0.0):
            turn = _ARROW_TO_POSITIVE_X if force_N > 0.0 else _ARROW_TO_NEGATIVE_X
        else:
            sign = 1.0 if force_N > 0.0 else -1.0
            turn = quaternion_from_axis_to((0.0, 0.0, 1.0), [sign * u for u in u_W])
        meshcat.SetProperty(path, "quaternion", turn, time_s)
        meshcat.SetProperty(self._arrow_shaft_path, "scale", [1.0, 1.0, shaft_m], time_s)
        meshcat.SetProperty(self._arrow_head_path, "position", [0.0, 0.0, shaft_m], time_s)

    def _on_initialize(self, context) -> EventStatus:
        self.create_geometry()
        self.draw(context)
        return EventStatus.Succeeded()

    def _on_periodic(self, context) -> EventStatus:
        self.draw(context)
        return EventStatus.Succeeded()

    def _on_forced(self, context) -> EventStatus:
        if not self._meshcat.HasPath(self._stage_child_paths[ROBOT_BUBBLE][0]):
            self.create_geometry()
        self.draw(context)
        return EventStatus.Succeeded()


def _length_or_zero(length_m: float) -> float:
    """A bubble length for display: NaN or negative -> 0 (the conservative
    reading would be "unknown", but drawing a huge bubble from a fault hides
    the scene; the controller, not this display, is responsible for safety)."""
    return length_m if length_m > 0.0 and math.isfinite(length_m) else 0.0
