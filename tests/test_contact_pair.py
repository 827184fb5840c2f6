"""The post-run contact analysis survives a failing narrow-phase query (docs/reliability.md)."""

import numpy as np
import pytest

from msea_drake.scenes.arm.diagram import (
    analytic_capsule_pair,
    build_arm_diagram,
    closest_geometry_pair,
)
from msea_drake.scenes.arm.scenario import load_arm_scenario


class _FailingQuery:
    """A QueryObject whose pair query throws, as FCL's GJK did in a campaign."""

    def __init__(self, query):
        self._query = query

    def ComputeSignedDistancePairClosestPoints(self, id_A, id_B):
        raise RuntimeError("The origin is outside of the polytope by 4.2e-15")

    def __getattr__(self, name):
        return getattr(self._query, name)


@pytest.fixture(scope="module")
def scene_query():
    built = build_arm_diagram(load_arm_scenario(), "IC")
    arm = built.scene.arm
    context = built.diagram.CreateDefaultContext()
    arm.set_initial_state(context)
    scene_graph = arm.scene_graph
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    return arm, query


def _segment_distance_m(point_W, X_WG, half_length_m):
    """Distance (m) from a point to a capsule's segment (its frame's z axis)."""
    p_G = X_WG.inverse() @ point_W
    return float(
        np.linalg.norm([p_G[0], p_G[1], p_G[2] - np.clip(p_G[2], -half_length_m, half_length_m)])
    )


def test_the_segment_solution_equals_drakes_for_every_capsule_pair(scene_query):
    from pydrake.geometry import Capsule

    arm, query = scene_query
    inspector = query.inspector()
    compared = 0
    for obstacle in arm.obstacles:
        for robot_id in arm.robot_geometry_ids:
            for obstacle_id in obstacle.geometry_ids:
                drake = query.ComputeSignedDistancePairClosestPoints(robot_id, obstacle_id)
                ours = analytic_capsule_pair(query, robot_id, obstacle_id)
                assert ours is not None
                # FCL's GJK stops at a tolerance: its distances differ from the
                # exact segment solution by up to 1.7e-6 m on this scene (5.5e-6
                # m on the whole body), its normals by up to 2e-3.
                assert ours.distance == pytest.approx(drake.distance, abs=1e-5)
                np.testing.assert_allclose(ours.nhat_BA_W, drake.nhat_BA_W, atol=5e-3)
                # Our witnesses lie on the two surfaces, |distance| apart along
                # the normal (exact; near-parallel segments have many closest
                # points, so they need not be FCL's).
                X_WA, X_WB = query.GetPoseInWorld(robot_id), query.GetPoseInWorld(obstacle_id)
                p_WCa, p_WCb = X_WA @ ours.p_ACa, X_WB @ ours.p_BCb
                for point_W, X_WG, geometry_id in (
                    (p_WCa, X_WA, robot_id),
                    (p_WCb, X_WB, obstacle_id),
                ):
                    shape = inspector.GetShape(geometry_id)
                    half_m = 0.5 * shape.length() if isinstance(shape, Capsule) else 0.0
                    assert _segment_distance_m(point_W, X_WG, half_m) == pytest.approx(
                        shape.radius(), abs=1e-12
                    )
                np.testing.assert_allclose(
                    p_WCa - p_WCb, ours.distance * np.asarray(ours.nhat_BA_W), atol=1e-12
                )
                compared += 1
    assert compared == len(arm.robot_geometry_ids) * sum(
        len(obstacle.geometry_ids) for obstacle in arm.obstacles
    )


def test_a_throwing_query_falls_back_to_the_same_closest_pair(scene_query):
    arm, query = scene_query
    for obstacle in arm.obstacles:
        expected = closest_geometry_pair(query, arm.robot_geometry_ids, obstacle.geometry_ids)
        fallback = closest_geometry_pair(
            _FailingQuery(query), arm.robot_geometry_ids, obstacle.geometry_ids
        )
        assert (fallback.id_A, fallback.id_B) == (expected.id_A, expected.id_B)
        assert fallback.distance == pytest.approx(expected.distance, abs=1e-5)
