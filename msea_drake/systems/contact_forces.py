"""The contact force on each body part of the person from the robot alone.

The plant's generalized contact force on a part's model instance is the sum
of every contact on that body. While the person touches nothing but the
robot (the default arm scene filters the person-table pairs), that is the
robot's force on the part. A part lying on the table (the clamp) also
carries the table's support, which is no robot-person contact: counted, it
would be the "contact force on the human" and the StageFsm's F_I (measured:
every controller's "peak" was the 886 N of a forearm starting 8 mm inside
the table, and MSEA sat in Stage III for the whole run).

:func:`robot_contact_forces_N` attributes the ContactResults per contact
pair instead: only the pairs of one robot body and one part's body count,
for point pairs (the force on body B) and hydroelastic contacts (the force
on the body of geometry M), each with its sign for the part.
:class:`RobotContactForces` is that function as a LeafSystem, the
drop-in for the generalized-force multiplexer when the person may touch
something else.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem


def body_of_geometry_map(plant, inspector, geometry_ids) -> dict:
    """geometry id -> the index of the plant body it is attached to.

    Args:
        plant: the finalized MultibodyPlant.
        inspector: its SceneGraph's ``model_inspector()``.
        geometry_ids: the geometries to map.
    """
    return {
        geometry_id: plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id)).index()
        for geometry_id in geometry_ids
    }


def robot_contact_forces_N(
    results, robot_bodies, part_bodies, body_of_geometry: dict
) -> np.ndarray:
    """The force (N, world) on each part from its contacts with the robot alone.

    Args:
        results: the plant's ContactResults.
        robot_bodies: the robot's body indices (a set).
        part_bodies: one body index per part.
        body_of_geometry: geometry id -> body index
            (:func:`body_of_geometry_map`) for the hydroelastic contacts;
            a geometry it does not hold (the table) is nobody's.

    Returns:
        (parts, 3): per part the sum of the robot-part contact forces on the
        part; every other contact on it (the table, another part) is left
        out.
    """
    slot = {body: index for index, body in enumerate(part_bodies)}
    forces = np.zeros((len(part_bodies), 3))

    def add(body_a, body_b, force_on_b):
        # A pair counts only when one side is the robot and the other a part.
        if body_b in slot and body_a in robot_bodies:
            forces[slot[body_b]] += force_on_b
        elif body_a in slot and body_b in robot_bodies:
            forces[slot[body_a]] -= force_on_b

    for index in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(index)
        add(info.bodyA_index(), info.bodyB_index(), info.contact_force())
    for index in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(index)
        surface = info.contact_surface()
        body_m = body_of_geometry.get(surface.id_M())
        body_n = body_of_geometry.get(surface.id_N())
        # F_Ac_W is the force on the body of M: the force on N is its negative.
        add(body_n, body_m, info.F_Ac_W().translational())
    return forces


class RobotContactForces(LeafSystem):
    """ContactResults -> the robot's contact force on each part (3 N each, world).

    Input ports:
        contact_results: the plant's ContactResults (abstract).

    Output ports:
        forces_N: per part [Fx, Fy, Fz] (N, world), the same layout as the
            multiplexer of the parts' generalized contact forces (a part's
            joints are world x, y, z prismatic joints).
    """

    def __init__(self, plant, inspector, robot_geometry_ids, part_bodies, part_geometry_ids):
        """
        Args:
            plant: the finalized MultibodyPlant.
            inspector: its SceneGraph's ``model_inspector()``.
            robot_geometry_ids: the robot's collision geometries.
            part_bodies: each part's body index, in obstacle order.
            part_geometry_ids: every part's collision geometries.
        """
        super().__init__()
        self._body_of_geometry = body_of_geometry_map(
            plant, inspector, (*robot_geometry_ids, *part_geometry_ids)
        )
        self._robot_bodies = frozenset(
            self._body_of_geometry[geometry_id] for geometry_id in robot_geometry_ids
        )
        self._part_bodies = tuple(part_bodies)
        self._results_port = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults())
        )
        self.DeclareVectorOutputPort("forces_N", 3 * len(self._part_bodies), self._calc)

    def _calc(self, context, output) -> None:
        results = self._results_port.Eval(context)
        forces = robot_contact_forces_N(
            results, self._robot_bodies, self._part_bodies, self._body_of_geometry
        )
        output.SetFromVector(forces.reshape(-1))
