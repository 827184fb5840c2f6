"""Types shared by the scene builders (slider and arm).

A scene hands the controller stack its obstacles as :class:`SceneObstacle`
records: what the range sensor measures against (the geometries), what the
safety bubble needs (the obstacle's state and ISO/TS 15066 body region), and
the Drake handles to look anything else up.
"""

import dataclasses

from pydrake.geometry import GeometryId
from pydrake.multibody.tree import ModelInstanceIndex, RigidBody
from pydrake.systems.framework import OutputPort

from msea_drake.core.iso15066 import BodyRegion


@dataclasses.dataclass(frozen=True)
class SceneObstacle:
    """One obstacle of a scene.

    Attributes:
        name: Unique name within the scene (e.g. ``"human_hand"``).
        model_instance: The obstacle's model instance in the scene's plant.
        body: The body carrying its collision geometries.
        geometry_ids: Its collision geometries (the range sensor measures the
            signed distance from the robot's geometries to these).
        state_output_port: Its state in world coordinates (the arm's human
            parts: [x, y, z (m), xdot, ydot, zdot (m/s)] of the body origin,
            the capsule's centre). It may belong to a small system next to
            the plant: evaluate it with
            ``port.Eval(port.get_system().GetMyContextFromRoot(root))``.
        body_region: The ISO/TS 15066 figures of the body region it models,
            or None for an object (the paper\'s slider obstacle).
    """

    name: str
    model_instance: ModelInstanceIndex
    body: RigidBody
    geometry_ids: tuple[GeometryId, ...]
    state_output_port: OutputPort
    body_region: BodyRegion | None = None
