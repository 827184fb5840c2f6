"""Was a run healthy? The arm job's verdict per controller.

Claims compare controllers. A verdict says whether one run did what an arm
on a task must do at all, whatever the controller. A run can hold every
claim and still be broken: an arm whose model cannot hold its home folds
onto the table, where IC and MSEA "compare" fine. :func:`run_health` judges
one run from its log, and names a reason for each thing that went wrong:

- **not finite**: a logged value is NaN or infinite;
- **not tracked**: the TCP's free-motion RMSE against the nominal reference
  (all ticks if none is free) is above :func:`tracking_bound_m`: the
  reference's own RMS excursion about its centre, at least
  ``TRACKING_FLOOR_M``. A TCP that stood still at the centre would score
  about that, so above it the arm does no better than not moving;
- **touched the table / touched itself**: the robot's collision geometry
  penetrates the table's, or two of its links that no joint joins penetrate
  each other, on a tick of the run (checked every ``CHECK_EVERY_TICKS``).
  The scene filters these collisions (only robot-person contacts are
  simulated), so a link that reaches the table passes into it: the check
  queries those pairs one by one. Pairs that already overlap at t = 0 (a
  base standing on the table) belong to the model, not to the run: they are
  left out;
- **joint at its limit**: a joint lies within ``JOINT_LIMIT_MARGIN_RAD`` of
  a position limit for more than ``JOINT_LIMIT_SHARE`` of the ticks.

Not judged yet: torque saturation (the commanded torque is clamped, and not
logged per tick).
"""

import math

import numpy as np

#: The least tracking bound (m): a reference that barely moves still allows this.
TRACKING_FLOOR_M = 0.05
#: Table and self contact are checked on every this many ticks (10 ms at 1 kHz).
CHECK_EVERY_TICKS = 10
#: A penetration deeper than this (m) is a contact (the solver's own overlap
#: of resting contact is far smaller).
PENETRATION_M = 1e-4
#: Within this of a limit (rad), a joint is at it.
JOINT_LIMIT_MARGIN_RAD = 1e-3
#: A joint at its limit for more than this share of the ticks is unhealthy.
JOINT_LIMIT_SHARE = 0.05
HEALTHY = "healthy"


def tracking_bound_m(reference) -> float:
    """The free-motion RMSE above which the task was not tracked (m, module doc).

    Args:
        reference: the scenario's CartesianReference (amplitudes a_j).
    """
    excursion = math.sqrt(sum(a * a for a in reference.amplitude_m) / 2.0)
    return max(excursion, TRACKING_FLOOR_M)


def _checked_pairs(arm) -> list:
    """(kind, id A, id B) of every robot-table and non-adjacent robot-robot pair.

    Explicit pairs: the scene filters the robot's collisions with the table
    and with itself (only robot-person contacts count as contact), so a
    query over the unfiltered pairs would never see them. Links joined by a
    joint always overlap at the joint: they are left out.
    """
    plant = arm.plant
    inspector = arm.scene_graph.model_inspector()
    robot = list(arm.robot_geometry_ids)
    body_of = {g: plant.GetBodyFromFrameId(inspector.GetFrameId(g)).index() for g in robot}
    adjacent = set()
    for joint_index in plant.GetJointIndices(arm.robot_model):
        joint = plant.get_joint(joint_index)
        pair = (joint.parent_body().index(), joint.child_body().index())
        adjacent.add(pair)
        adjacent.add(pair[::-1])
    pairs = [("the table", g, t) for g in robot for t in arm.table_geometry_ids]
    for i, a in enumerate(robot):
        for b in robot[i + 1 :]:
            if body_of[a] != body_of[b] and (body_of[a], body_of[b]) not in adjacent:
                pairs.append(("itself", a, b))
    return pairs


def _penetrating_pairs(query, pairs, names: dict) -> set:
    """(kind, name pair) of the checked pairs that penetrate deeper than PENETRATION_M."""
    found = set()
    for kind, a, b in pairs:
        try:
            distance = query.ComputeSignedDistancePairClosestPoints(a, b).distance
        except RuntimeError:
            continue  # a shape pair the narrow phase cannot do: not judged
        if distance < -PENETRATION_M:
            found.add((kind, tuple(sorted((names[a], names[b])))))
    return found


def _body_names(arm) -> dict:
    """Geometry id -> the name of its robot link, or "table"."""
    inspector = arm.scene_graph.model_inspector()
    names = {
        g: arm.plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name()
        for g in arm.robot_geometry_ids
    }
    names.update({g: "table" for g in arm.table_geometry_ids})
    return names


def contact_findings(built, log) -> list[str]:
    """Reasons for the robot touching the table or itself (module doc)."""
    arm = built.scene.arm
    plant = arm.plant
    pairs = _checked_pairs(arm)
    names = _body_names(arm)
    context = built.diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    scene_graph_context = arm.scene_graph.GetMyContextFromRoot(context)
    query_port = arm.scene_graph.get_query_output_port()
    states = log.plant_state
    first = {}
    initial = None
    for tick in range(0, states.shape[1], CHECK_EVERY_TICKS):
        plant.SetPositionsAndVelocities(plant_context, states[:, tick])
        found = _penetrating_pairs(query_port.Eval(scene_graph_context), pairs, names)
        if initial is None:
            initial = found  # the model's own overlaps at t = 0
            # Only pairs that are apart at t = 0 are checked from here on.
            pairs = [
                pair
                for pair in pairs
                if (pair[0], tuple(sorted((names[pair[1]], names[pair[2]])))) not in initial
            ]
            continue
        for key in found:
            tick0, count = first.get(key, (tick, 0))
            first[key] = (tick0, count + 1)
    reasons = []
    for (kind, names), (tick, count) in sorted(first.items(), key=lambda item: item[1][0]):
        reasons.append(
            f"the arm touched {kind}: {names[0]} / {names[1]} from t = "
            f"{log.time_s[tick]:.3f} s, on {count} of the checked ticks"
        )
    return reasons


def joint_limit_findings(built, log) -> list[str]:
    """Reasons for joints that sat at a position limit (module doc)."""
    info = built.scene.control.info
    q = log.robot_position_rad
    limits = np.asarray(info.position_limits_rad)
    reasons = []
    for index, name in enumerate(info.joint_names):
        low, high = limits[index]
        at_limit = (q[index] <= low + JOINT_LIMIT_MARGIN_RAD) | (
            q[index] >= high - JOINT_LIMIT_MARGIN_RAD
        )
        share = float(np.mean(at_limit)) if q.shape[1] else 0.0
        if share > JOINT_LIMIT_SHARE:
            reasons.append(
                f"joint {name} sat at its limit for {100 * share:.0f} % of the run "
                f"(more than {100 * JOINT_LIMIT_SHARE:.0f} %)"
            )
    return reasons


def run_health(built, log, metrics: dict):
    """``"healthy"``, or ``{"verdict": "unhealthy", "reasons": [...]}`` (module doc).

    Args:
        built: the run's ArmDiagram.
        log: its ArmRunLog.
        metrics: its ``arm_metrics``.
    """
    reasons = []
    if not metrics.get("all_finite", True):
        reasons.append("a logged value is not finite")
    bound = tracking_bound_m(built.scenario.reference)
    rmse = metrics.get("tracking_rmse_free_m")
    which = "free-motion"
    if rmse is None:
        rmse, which = metrics.get("tracking_rmse_m"), "all-ticks"
    if rmse is not None and not rmse <= bound:
        reasons.append(
            f"the task was not tracked: {which} TCP RMSE {rmse:.3f} m, above {bound:.3f} m "
            "(the reference's own RMS excursion)"
        )
    reasons += contact_findings(built, log)
    reasons += joint_limit_findings(built, log)
    return HEALTHY if not reasons else {"verdict": "unhealthy", "reasons": reasons}
