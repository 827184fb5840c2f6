"""ArmBubbleVisualizer: the arm's safety bubbles along u in Meshcat, in stage colours.

For the critical obstacle (the FSM's choice) it draws, every publish:

- ``{prefix}/robot_bubble``: a sphere at the robot's closest point C of
  radius d_R (the braking distance along u of eq. 7's metric);
- ``{prefix}/obstacle_bubble``: a sphere at the obstacle's closest point of
  radius d_O (the obstacle's bubble, eq. 10);
- ``{prefix}/axis``: a thin rod from C along u to the obstacle's closest point;
- ``{prefix}/legend`` (once :meth:`ArmBubbleVisualizer.set_legend_pose` has
  placed it): a text plane, as the slider's (``meshcat_text.legend_png``),
  saying what the stage colours, the bubbles and the contact arrows of
  Drake's ContactVisualizer mean.

Colours are the applied stage's (``bubble_visualizer.STAGE_COLORS_RGB``:
grey-blue for IC and SEA, green / yellow / red for Stages I / II / III). As
in the slider's visualizer, a replay cannot animate ``color``, so each shape
has one child per stage colour and the stage toggles ``visible``; sizes and
places use the ``scale``, ``position`` and ``quaternion`` properties with the
Context's time, so they are part of a recording too. The system keeps no
Python state that changes during a simulation.
"""

import math

import numpy as np
from pydrake.geometry import Cylinder, Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.framework import EventStatus, LeafSystem

from msea_drake.core.validation import require_int_at_least, require_positive
from msea_drake.systems.arm_task_controller import TASK_TELEMETRY_FIELDS
from msea_drake.systems.bubble_visualizer import STAGE_COLORS_RGB
from msea_drake.systems.controller import TELEMETRY_FIELDS
from msea_drake.systems.meshcat_text import image_plane, legend_png, png_size_px
from msea_drake.systems.stage_fsm import DECISION_FIELDS

STAGE_INDICES = tuple(sorted(STAGE_COLORS_RGB))
_CLOSEST = tuple(TASK_TELEMETRY_FIELDS.index(f"closest_{axis}_m") for axis in "xyz")
_AXIS = tuple(TASK_TELEMETRY_FIELDS.index(f"axis_{axis}") for axis in "xyz")
_STAGE = TELEMETRY_FIELDS.index("applied_stage")
_CRITICAL = DECISION_FIELDS.index("critical_obstacle")
_BRAKING = DECISION_FIELDS.index("braking_distance_m")
_BUBBLE = DECISION_FIELDS.index("obstacle_bubble_m")
#: Smallest drawn radius or length (m), so that a zero size stays visible.
_MIN_SIZE_M = 0.003
#: Largest drawn radius (m).
_MAX_RADIUS_M = 0.3
#: The legend is rendered as the slider's (6 m at meshcat_text.PIXELS_PER_M:
#: 1200 pixels wide, sharp when it spans a browser window) and then shown at
#: the width the scene asks for.
_LEGEND_RENDER_WIDTH_M = 6.0
_LEGEND_RENDER_ROW_M = 0.3


def _quaternion_z_to(direction: np.ndarray) -> list[float]:
    """The quaternion [x, y, z, w] (three.js order) turning +z onto a unit vector."""
    z = np.array([0.0, 0.0, 1.0])
    cross = np.cross(z, direction)
    dot = float(z @ direction)
    if dot < -0.999999:
        return [1.0, 0.0, 0.0, 0.0]  # 180 degrees about x (x, y, z, w)
    quaternion = np.array([cross[0], cross[1], cross[2], 1.0 + dot])
    quaternion /= np.linalg.norm(quaternion)
    return quaternion.tolist()


def arm_legend_rows(newtons_per_m: float, force_rgb, moment_rgb) -> tuple:
    """The legend's rows: (kind, rgb, text) entries for ``meshcat_text.legend_png``.

    Args:
        newtons_per_m: the ContactVisualizer's arrow scale (N per m).
        force_rgb, moment_rgb: its force and moment arrows' colours (0-1).
    """
    names = {0: "no stages (IC, SEA)", 1: "Stage I", 2: "Stage II", 3: "Stage III"}
    return (
        (
            (
                "title",
                (0.0, 0.0, 0.0),
                "along u, by stage: robot braking distance $d_R$, obstacle bubble $d_O$",
            ),
        ),
        tuple(("swatch", STAGE_COLORS_RGB[index], names[index]) for index in (1, 2, 3, 0)),
        (
            ("arrow", tuple(force_rgb), f"contact force on the robot: 1 m = {newtons_per_m:g} N"),
            ("arrow", tuple(moment_rgb), "moment"),
        ),
    )


def arm_legend_png(rows: tuple) -> bytes:
    """The legend image of ``rows`` (PNG bytes, cached by ``legend_png``)."""
    return legend_png(rows, _LEGEND_RENDER_WIDTH_M, _LEGEND_RENDER_ROW_M)


class ArmBubbleVisualizer(LeafSystem):
    """Draws the critical obstacle's bubbles and axis (module doc).

    Input ports:
        task_telemetry: ``ArmTaskController``'s ``task_telemetry``.
        obstacle_witness_W: the range sensor's obstacle points (3 N).
        decision: the StageFsm's ``decision``.
        telemetry: the stack controller's ``telemetry`` (its applied stage).
    """

    def __init__(
        self,
        meshcat: Meshcat,
        num_obstacles: int,
        *,
        prefix: str = "/msea/arm",
        publish_period_s: float = 1.0 / 32.0,
        opacity: float = 0.35,
        newtons_per_m: float = 100.0,
        force_rgb: tuple[float, float, float] = (0.05, 0.05, 0.05),
        moment_rgb: tuple[float, float, float] = (0.55, 0.15, 0.75),
    ):
        """See the class doc.

        Args:
            meshcat: where to draw.
            num_obstacles: N, the range sensor's obstacles.
            prefix: the Meshcat path of the shapes.
            publish_period_s: > 0, the drawing period (s).
            opacity: of the bubbles, in [0, 1].
            newtons_per_m: > 0, the ContactVisualizer's arrow scale (N per m
                of arrow), for the legend.
            force_rgb, moment_rgb: the ContactVisualizer's arrow colours
                (0-1), for the legend.
        """
        super().__init__()
        self._meshcat = meshcat
        self._count = require_int_at_least("num_obstacles", num_obstacles, 1)
        self._prefix = prefix
        self._opacity = opacity
        self._newtons_per_m = require_positive("newtons_per_m", newtons_per_m)
        self._force_rgb = tuple(force_rgb)
        self._moment_rgb = tuple(moment_rgb)
        self._legend = None  # (X_WL, width in m) once placed
        self._task_port = self.DeclareVectorInputPort("task_telemetry", len(TASK_TELEMETRY_FIELDS))
        self._witness_port = self.DeclareVectorInputPort("obstacle_witness_W", 3 * self._count)
        self._decision_port = self.DeclareVectorInputPort("decision", len(DECISION_FIELDS))
        self._telemetry_port = self.DeclareVectorInputPort("telemetry", len(TELEMETRY_FIELDS))
        self.DeclarePeriodicPublishEvent(
            require_positive("publish_period_s", publish_period_s), 0.0, self._publish
        )
        self.DeclareInitializationPublishEvent(self._initialize)

    def path(self, name: str) -> str:
        """The Meshcat path of ``robot_bubble``, ``obstacle_bubble``, ``axis`` or ``legend``."""
        return f"{self._prefix}/{name}"

    def legend_rows(self) -> tuple:
        """The legend's rows (:func:`arm_legend_rows` with this system's arrows)."""
        return arm_legend_rows(self._newtons_per_m, self._force_rgb, self._moment_rgb)

    def legend_png(self) -> bytes:
        """The legend image (PNG bytes)."""
        return arm_legend_png(self.legend_rows())

    def legend_aspect(self) -> float:
        """The legend's height / width."""
        width_px, height_px = png_size_px(self.legend_png())
        return height_px / width_px

    def set_legend_pose(self, X_WL: RigidTransform, width_m: float) -> None:
        """Places the legend: its lower-left corner's pose in world and its width (m).

        The legend plane lies in its frame's x-z plane facing -y; it is drawn
        at the next initialization (before the simulation starts).
        """
        self._legend = (RigidTransform(X_WL), require_positive("legend width_m", width_m))

    def _initialize(self, context):
        meshcat = self._meshcat
        for name in ("robot_bubble", "obstacle_bubble", "axis"):
            for index in STAGE_INDICES:
                r, g, b = STAGE_COLORS_RGB[index]
                shape = Cylinder(0.004, 1.0) if name == "axis" else Sphere(1.0)
                alpha = 0.9 if name == "axis" else self._opacity
                child = f"{self.path(name)}/stage_{index}"
                meshcat.SetObject(child, shape, Rgba(r, g, b, alpha))
                if name == "axis":
                    # The rod from z = 0 to z = 1 of its parent (scaled).
                    meshcat.SetProperty(child, "position", [0.0, 0.0, 0.5])
        if self._legend is not None:
            X_WL, width_m = self._legend
            shape, _ = image_plane(self.legend_png(), width_m, "legend")
            meshcat.SetObject(self.path("legend"), shape, Rgba(1.0, 1.0, 1.0, 1.0))
            meshcat.SetTransform(self.path("legend"), X_WL)
        return self._publish(context)

    def _publish(self, context):
        meshcat = self._meshcat
        time_s = context.get_time()
        task = self._task_port.Eval(context)
        decision = self._decision_port.Eval(context)
        stage = self._telemetry_port.Eval(context)[_STAGE]
        stage_index = int(stage) if stage in STAGE_COLORS_RGB else 0
        critical = decision[_CRITICAL]
        row = int(critical) if 0 <= critical < self._count else 0
        closest = np.array([task[i] for i in _CLOSEST])
        axis = np.array([task[i] for i in _AXIS])
        witness = self._witness_port.Eval(context)[3 * row : 3 * row + 3]
        shown = bool(
            np.isfinite(closest).all() and np.isfinite(witness).all() and np.isfinite(axis).all()
        )
        sizes = {
            "robot_bubble": decision[_BRAKING],
            "obstacle_bubble": decision[_BUBBLE],
        }
        places = {"robot_bubble": closest, "obstacle_bubble": witness}
        for name in ("robot_bubble", "obstacle_bubble", "axis"):
            path = self.path(name)
            meshcat.SetProperty(path, "visible", shown, time_s)
            if not shown:
                continue
            if name == "axis":
                length = max(float(np.linalg.norm(witness - closest)), _MIN_SIZE_M)
                meshcat.SetProperty(path, "position", closest.tolist(), time_s)
                meshcat.SetProperty(path, "quaternion", _quaternion_z_to(axis), time_s)
                meshcat.SetProperty(path, "scale", [1.0, 1.0, length], time_s)
            else:
                size = sizes[name]
                radius = min(max(size if math.isfinite(size) else 0.0, _MIN_SIZE_M), _MAX_RADIUS_M)
                meshcat.SetProperty(path, "position", places[name].tolist(), time_s)
                meshcat.SetProperty(path, "scale", [radius] * 3, time_s)
            for index in STAGE_INDICES:
                meshcat.SetProperty(
                    f"{path}/stage_{index}", "visible", index == stage_index, time_s
                )
        return EventStatus.Succeeded()
