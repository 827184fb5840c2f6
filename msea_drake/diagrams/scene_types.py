"""Types shared by every scene (the slider, the arm, your own)."""

import dataclasses

from pydrake.multibody.tree import ModelInstanceIndex, RigidBody
from pydrake.systems.framework import OutputPort


@dataclasses.dataclass(frozen=True)
class SceneObstacle:
    """One obstacle of a scene, as the MSEA stack sees it.

    Attributes:
        name: a label (e.g. "obstacle", "hand").
        model_instance: its model instance in the plant.
        body: the body whose geometries the range sensor measures.
        geometry_ids: its collision GeometryIds (tuple).
        state_output_port: its plant state (or a world-frame version of it).
        body_region: what it stands for: a body-region entry (mass, stiffness,
            force limits) or None for an object.
    """

    name: str
    model_instance: ModelInstanceIndex
    body: RigidBody
    geometry_ids: tuple
    state_output_port: OutputPort
    body_region: object = None
