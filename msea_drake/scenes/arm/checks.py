"""Checked before the run: an arm scenario against its own model (docs/robot_checks.md).

:func:`check_arm_scenario` runs once when an arm job starts
(``msea_drake.scenes.arm.job.run_arm``), before anything is simulated. Each
check reads the scenario and the arm's model, changes nothing, and on a
failure raises one :class:`msea_drake.config.ScenarioError`, whose ``str``
is one line, ``"<YAML key>: <value>: <what is expected; how to fix it>"``,
the line the command line prints after ``error:`` (exit code 2). The
checks, cheapest first:

- **joints, home in its limits, TCP frame**: checked when the scenario is
  built (``ArmScenario`` builds the controller's plant, and
  ``msea_drake.robots.model`` refuses the keys the model contradicts):
  every movable joint is in q or locked (``robot.locked_joints_rad``), a
  ``<mimic>`` joint is refused by name unless it is locked with its
  leader, q_home has one value per joint of q, inside the limits, and
  ``robot.tcp_frame`` is a frame of the model. :func:`check_joints`
  re-reads the plan.
- **reachable** (:func:`check_waypoints`): the TCP reaches each of
  ``WAYPOINT_COUNT`` points of the reference over its period (its
  orientation held) by the run's own inverse kinematics, the first (t = 0,
  the run's q(0)) seeded from the home, each next one from the one
  before, as the controller tracks it.
- **collision-free** (:func:`check_collision_free`): at the home and at
  q(0), no link penetrates the table or another link that no joint joins
  to it (deeper than ``PENETRATION_M``).
- **gravity** (:func:`check_gravity`): at the home and at every waypoint's
  posture, |tau_g,i| <= ``GRAVITY_SHARE`` tau_max,i for every joint.
- **perception range** (:func:`check_perception_range`): d_P is at least
  the distance the TCP and the hand close while the estimator fills its
  window, plus the TCP's braking distance.
- **camera view** (:func:`check_camera_view`, a depth camera only): every
  waypoint and the hand's path lie in the camera's field of view, within
  its depth range.
"""

import functools
import math
import re

import numpy as np
from pydrake.geometry import Box
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction
from pydrake.systems.framework import DiagramBuilder

from msea_drake.config import ScenarioError
from msea_drake.core.depth_geometry import look_at_rotation
from msea_drake.robots.model import RobotModelConfig, add_robot_model, joint_plan
from msea_drake.scenes.arm.control_plant import make_arm_control_plant
from msea_drake.scenes.arm.inverse_kinematics import tcp_path_postures
from msea_drake.scenes.arm.scenario import ArmScenario, load_arm_scenario

#: The points of the reference checked for reach, over one period (or the
#: run, if shorter): 16 resolve a sweep's turning points to 1/16 of its
#: period, at ~1-2 ms of inverse kinematics each.
WAYPOINT_COUNT = 16
#: Gravity may take at most this share of a joint's torque limit. The rest
#: (20 %) is what the controller has left for the task itself: accelerating
#: along the reference, the impedance's corrections, rejecting a contact
#: force and braking in Stage II. The shipped arms use at most 41 % at the
#: home and on the waypoints (docs/robot_checks.md); an arm past 80 % holds
#: itself but has next to nothing left for the task.
GRAVITY_SHARE = 0.8
#: A penetration deeper than this (m) is a collision at the home or q(0).
#: Above the millimetre that convex hulls of a tightly drawn model may
#: overlap at a joint they do not share, far below a link in the table.
PENETRATION_M = 2e-3

# tcp_inverse_kinematics words its failure "... (pose error 0.123)".
_POSE_ERROR = re.compile(r"pose error ([0-9.eE+-]+)")


def _shown(value) -> str:
    """A number or a vector as a user writes it (no numpy reprs): 0.5, [0.5, 0.0]."""
    if np.ndim(value):
        return "[" + ", ".join(_shown(item) for item in np.ravel(value)) + "]"
    return f"{float(value):.4g}"


def check_joints(scenario: ArmScenario):
    """The plan of the arm's joints, every movable joint accounted for.

    The plan's own refusals (an unknown or out-of-limits
    ``robot.locked_joints_rad`` entry, a ``<mimic>`` joint that the task
    moves) are raised when the scenario is built; this re-reads the plan and
    checks that q is exactly its task joints.

    Args:
        scenario: the arm scenario.

    Returns:
        The :class:`msea_drake.robots.model.JointPlan`.

    Raises:
        ScenarioError: ``robot.model`` if the controller's q is not the
            plan's task joints (a model this library reads wrongly).
    """
    config = scenario.robot
    plan = joint_plan(config)
    names = make_arm_control_plant(config).info.joint_names
    if tuple(names) != plan.task_joints:
        raise ScenarioError(
            "robot.model",
            repr(config.model),
            f"its joints of q ({', '.join(names)}) must be the chain to robot.tcp_frame "
            f"({', '.join(plan.task_joints)}); report the model file",
        )
    return plan


def reference_times_s(scenario: ArmScenario) -> np.ndarray:
    """The times (s) of the checked waypoints: ``WAYPOINT_COUNT`` over one period.

    The period is that of the slowest moving axis, 2 pi / min w_j, and at
    most the run (``duration_s``); a reference that does not move has the
    one point at t = 0. A held reference (``hold_after_s``) holds its last
    point, which ``CartesianReference.position_m`` returns past t_h.
    """
    omegas = [w for w in scenario.reference.angular_frequency_rad_per_s if w > 0.0]
    if not omegas:
        return np.zeros(1)
    horizon_s = min(2.0 * math.pi / min(omegas), scenario.duration_s)
    return np.linspace(0.0, horizon_s, WAYPOINT_COUNT, endpoint=False)


def check_waypoints(scenario: ArmScenario) -> list:
    """Every waypoint of the reference is reachable by IK from the home.

    Args:
        scenario: the arm scenario.

    Returns:
        (t (s), p_ref (m), q (rad)) per waypoint; the first is the run's
        q(0) (``scene_config``'s IK from the home).

    Raises:
        ScenarioError: ``reference``, naming the waypoint that the TCP
            cannot reach.
    """
    control = make_arm_control_plant(scenario.robot)
    postures = tcp_path_postures(control, scenario.reference, reference_times_s(scenario))
    for time_s, position, q in postures:
        if isinstance(q, ValueError):
            raise _unreachable(scenario, control, time_s, position, q) from q
    return postures


def _unreachable(scenario, control, time_s, position, error) -> ScenarioError:
    robot = scenario.robot
    context = control.plant.CreateDefaultContext()
    base = control.plant.GetFrameByName(control.info.base_frame_name).CalcPoseInWorld(context)
    distance_m = float(np.linalg.norm(np.subtract(position, base.translation())))
    match = _POSE_ERROR.search(str(error))
    residual = f", pose error {float(match[1]):.3g} left" if match else ""
    return ScenarioError(
        "reference",
        f"p_ref({time_s:.3f} s) = {_shown(position)} m",
        f"must be reachable by robot.tcp_frame {robot.tcp_frame!r} with orientation_rpy_rad "
        f"{_shown(scenario.reference.orientation_rpy_rad)} by IK from robot.home_position_rad"
        f"{residual}; it is {distance_m:.3f} m from the base; move reference.center_m "
        "toward the base, shrink reference.amplitude_m, or change robot.home_position_rad "
        "or robot.base_position_m",
    )


def check_gravity(scenario: ArmScenario, postures=()) -> float:
    """The torque limits hold the arm against gravity, with ``GRAVITY_SHARE`` margin.

    Args:
        scenario: the arm scenario.
        postures: (t, p_ref, q) of the waypoints (:func:`check_waypoints`),
            checked after the home.

    Returns:
        The largest |tau_g,i| / tau_max,i over the joints and postures.

    Raises:
        ScenarioError: ``robot.torque_limits_N_m[i]`` when the scenario
            sets the limits, else ``robot.home_position_rad`` (at the
            home) or ``reference`` (at a waypoint), naming the joint, the
            torque gravity needs and the limit.
    """
    control = make_arm_control_plant(scenario.robot)
    plant = control.plant
    context = plant.CreateDefaultContext()
    limits = np.asarray(control.torque_limits_N_m)
    names = control.info.joint_names
    home = control.info.home_position_rad
    worst = 0.0
    checked = [("at the home", None, home)] + [
        (f"at p_ref({time_s:.3f} s)", position, q) for time_s, position, q in postures
    ]
    for label, position, q in checked:
        plant.SetPositions(context, q)
        # tau_g is the generalized force gravity applies: holding needs -tau_g.
        gravity = np.abs(plant.CalcGravityGeneralizedForces(context))
        shares = gravity / limits
        worst = max(worst, float(shares.max()))
        index = int(np.argmax(shares))
        if shares[index] <= GRAVITY_SHARE:
            continue
        problem = (
            f"gravity needs {gravity[index]:.1f} N m on joint {names[index]} {label}, more "
            f"than {GRAVITY_SHARE:.0%} of its limit ({GRAVITY_SHARE * limits[index]:.1f} N m)"
        )
        if scenario.robot.torque_limits_N_m is not None:
            raise ScenarioError(
                f"robot.torque_limits_N_m[{index}]",
                f"{limits[index]:.4g} N m",
                f"must be at least {gravity[index] / GRAVITY_SHARE:.1f} N m: {problem}; raise "
                "it (up to the model's effort limit), or choose a posture nearer the vertical",
            )
        if position is None:
            raise ScenarioError(
                "robot.home_position_rad",
                _shown(home),
                f"must be a posture the arm holds with margin: {problem} (the model's "
                "limit); choose a home nearer the vertical",
            )
        raise ScenarioError(
            "reference",
            f"{label[3:]} = {_shown(position)} m",
            f"must lie where the arm holds itself with margin: {problem} (the model's "
            "limit); move reference.center_m nearer the base, or change "
            "robot.home_position_rad",
        )
    return worst


@functools.lru_cache(maxsize=8)
def _collision_world(robot: RobotModelConfig, table_size_m: tuple, table_center_xy_m: tuple):
    """A plant of the arm (its collision geometry) and the table's box, for queries.

    The table is the scene's (``msea_drake.scenes.arm.world``): the box of
    ``scene.table_size_m`` at ``scene.table_center_xy_m``, its top at the
    base's height. Drake's own filters leave out the pairs that always
    touch: geometries of one body, bodies that a joint joins, and bodies
    welded together (the base standing on the table is welded to the
    world, the table's body).

    Returns:
        (diagram, plant, scene_graph, the arm's model instance).
    """
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    model = add_robot_model(plant, robot)
    x_m, y_m = table_center_xy_m
    z_m = robot.base_position_m[2] - 0.5 * table_size_m[2]
    plant.RegisterCollisionGeometry(
        plant.world_body(),
        RigidTransform([x_m, y_m, z_m]),
        Box(*table_size_m),
        "table",
        CoulombFriction(0.2, 0.2),
    )
    plant.Finalize()
    return builder.Build(), plant, scene_graph, model


def check_collision_free(scenario: ArmScenario, postures=()) -> None:
    """At the home and at q(0) the arm is clear of the table and of itself.

    Args:
        scenario: the arm scenario.
        postures: (t, p_ref, q) of the waypoints; the first one's q is q(0).

    Raises:
        ScenarioError: ``robot.home_position_rad`` (at the home) or
            ``reference`` (at q(0)), naming the two bodies and the depth.
    """
    robot = scenario.robot
    try:
        diagram, plant, scene_graph, model = _collision_world(
            robot, scenario.scene.table_size_m, scenario.scene.table_center_xy_m
        )
    except ScenarioError:
        raise
    except ValueError as error:  # the collision meshes' conversion (robots.collision)
        raise ScenarioError(
            "robot.collision",
            repr(robot.collision),
            f"must prepare robot.model's collision geometry, which failed: "
            f"{' '.join(str(error).split())}",
        ) from error
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    query_port = scene_graph.get_query_output_port()
    inspector = scene_graph.model_inspector()

    def name(geometry) -> str:
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(geometry))
        return "the table" if body.index() == plant.world_body().index() else body.name()

    home = make_arm_control_plant(robot).info.home_position_rad
    checked = [("robot.home_position_rad", "at the home", home)]
    if postures:
        checked.append(("reference", "at q(0), the run's start", postures[0][2]))
    for key, label, q in checked:
        plant.SetPositions(plant_context, model, q)
        query = query_port.Eval(scene_graph.GetMyContextFromRoot(context))
        try:
            pairs = query.ComputePointPairPenetration()
        except RuntimeError:
            continue  # a shape pair Drake's narrow phase cannot do: not judged (as health.py)
        deepest = max(pairs, key=lambda pair: pair.depth, default=None)
        if deepest is None or deepest.depth <= PENETRATION_M:
            continue
        first, second = sorted((name(deepest.id_A), name(deepest.id_B)))
        what = "the table" if "the table" in (first, second) else "itself"
        problem = (
            f"{label}, {first} and {second} overlap by {1000 * deepest.depth:.1f} mm "
            f"(the arm touches {what})"
        )
        if key == "robot.home_position_rad":
            raise ScenarioError(
                key,
                _shown(q),
                f"must be collision-free: {problem}; choose a home with every link above "
                "the table and apart",
            )
        raise ScenarioError(
            key,
            f"p_ref(0) = {_shown(postures[0][1])} m",
            f"must be reached collision-free: {problem}; raise reference.center_m, or "
            "change robot.home_position_rad (the IK's seed)",
        )


def stopping_distance_m(scenario: ArmScenario) -> float:
    """How near the person may be first perceived so that the TCP can still stop (m).

    (v_R + v_H) t_w + v_R^2 / (2 a): the TCP at the reference's peak speed
    v_R and the hand at its path's peak speed v_H close while the estimator
    fills its window t_w (``window_size`` samples of ``sample_period_s``,
    plus a depth camera's latency); then the TCP brakes at ``ssm``'s
    deceleration a, the one the protective stop applies.
    """
    v_robot = scenario.reference.max_speed_m_per_s
    path = scenario.scene.human_path
    v_human = (
        math.pi
        * float(
            np.linalg.norm(
                np.subtract(path.hand_extended_position_m, path.hand_retracted_position_m)
            )
        )
        / path.period_s
    )
    window_s = scenario.estimator.window_size * scenario.estimator.sample_period_s
    if scenario.sensor.kind == "depth_camera":
        window_s += scenario.sensor.camera.latency_s
    braking_m = v_robot**2 / (2.0 * scenario.ssm.deceleration_m_per_s2)
    return (v_robot + v_human) * window_s + braking_m


def check_perception_range(scenario: ArmScenario) -> float:
    """The perception range d_P covers the stopping distance.

    Returns:
        The stopping distance (m, :func:`stopping_distance_m`).

    Raises:
        ScenarioError: ``estimator.perception_range_m``.
    """
    needed_m = stopping_distance_m(scenario)
    estimator = scenario.estimator
    if estimator.perception_range_m >= needed_m:
        return needed_m
    path = scenario.scene.human_path
    raise ScenarioError(
        "estimator.perception_range_m",
        f"{estimator.perception_range_m:.4g} m",
        f"must be at least {needed_m:.3f} m, so that the person is perceived before the TCP "
        f"can no longer stop: the TCP ({scenario.reference.max_speed_m_per_s:.2f} m/s) and "
        f"the hand (scene.human_path, period {path.period_s:.4g} s) close during the "
        f"estimator's window ({estimator.window_size} x {estimator.sample_period_s:.4g} s), "
        f"then the TCP brakes at ssm.deceleration_m_per_s2 = "
        f"{scenario.ssm.deceleration_m_per_s2:.4g} m/s^2; raise it, or slow the reference",
    )


def workspace_points_m(scenario: ArmScenario, postures=()) -> list:
    """(label, point (m)) of the task's workspace: the waypoints and the hand's path."""
    points = [(f"p_ref({time_s:.3f} s)", position) for time_s, position, _ in postures]
    if not points:
        points = [("p_ref(0)", scenario.reference.position_m(0.0))]
    path = scenario.scene.human_path
    points.append(("scene.human_path.hand_retracted_position_m", path.hand_retracted_position_m))
    points.append(("scene.human_path.hand_extended_position_m", path.hand_extended_position_m))
    return points


def check_camera_view(scenario: ArmScenario, postures=()) -> None:
    """A depth camera sees the workspace: each point in its image and depth range.

    Args:
        scenario: the arm scenario (nothing is checked unless
            ``sensor.kind`` is "depth_camera").
        postures: (t, p_ref, q) of the waypoints.

    Raises:
        ScenarioError: ``sensor.camera.target_m`` for a point outside the
            image, ``sensor.camera.max_depth_m`` / ``min_depth_m`` for one
            beyond the depth range.
    """
    if scenario.sensor.kind != "depth_camera":
        return
    # As the run places it (the file's pose, or the scene's placement).
    camera = scenario.sensor_config().camera
    rotation = look_at_rotation(camera.position_m, camera.target_m)
    # The pinhole of Drake's CameraInfo(width, height, fov_y): square pixels.
    focal_px = 0.5 * camera.height_px / math.tan(0.5 * camera.fov_y_rad)
    half_x = 0.5 * camera.width_px / focal_px
    half_y = 0.5 * camera.height_px / focal_px
    for label, point in workspace_points_m(scenario, postures):
        x, y, z = rotation.T @ np.subtract(point, camera.position_m)
        where = f"{label} = {_shown(point)} m"
        if z > 0.0 and abs(x) <= half_x * z and abs(y) <= half_y * z:
            if z > camera.max_depth_m:
                raise ScenarioError(
                    "sensor.camera.max_depth_m",
                    f"{camera.max_depth_m:.4g} m",
                    f"must reach the workspace: {where} is {z:.3f} m deep; raise it, or "
                    "move sensor.camera.position_m nearer",
                )
            if z < camera.min_depth_m:
                raise ScenarioError(
                    "sensor.camera.min_depth_m",
                    f"{camera.min_depth_m:.4g} m",
                    f"must be below the workspace's depth: {where} is {z:.3f} m deep; "
                    "lower it, or move sensor.camera.position_m away",
                )
            continue
        angle = math.degrees(math.atan2(math.hypot(x, y), z))
        raise ScenarioError(
            "sensor.camera.target_m",
            _shown(camera.target_m),
            f"must aim the camera (at sensor.camera.position_m {_shown(camera.position_m)}) "
            f"so that it sees the workspace: {where} is {angle:.0f} deg off its axis, outside "
            f"the image (half-angles {math.degrees(math.atan(half_x)):.0f} x "
            f"{math.degrees(math.atan(half_y)):.0f} deg); aim it at the workspace, or widen "
            "sensor.camera.fov_y_rad",
        )


def load_checked_arm_scenario(path=None) -> ArmScenario:
    """``load_arm_scenario(path)``, then :func:`check_arm_scenario` on it.

    For an entry point that loads one scenario and runs it (or samples
    around it): the checks fail it at load, as bad input.

    Raises:
        ScenarioError: for a bad file or value, or a failed check.
    """
    scenario = load_arm_scenario(path)
    check_arm_scenario(scenario)
    return scenario


@functools.lru_cache(maxsize=32)
def check_arm_scenario(scenario: ArmScenario) -> dict:
    """Runs every check (module doc) once per scenario; raises the first failure.

    Args:
        scenario: the arm scenario (hashable; the result is cached per
            scenario, so a job that starts many runs checks it once).

    Returns:
        What passed, for a report: ``{"locked_joints_rad", "waypoints",
        "gravity_share", "stopping_distance_m"}``.

    Raises:
        ScenarioError: one line naming the YAML key (module doc).
    """
    plan = check_joints(scenario)
    postures = check_waypoints(scenario)
    check_collision_free(scenario, postures)
    share = check_gravity(scenario, postures)
    stopping_m = check_perception_range(scenario)
    check_camera_view(scenario, postures)
    return {
        "locked_joints_rad": dict(plan.locked_joints_rad),
        "waypoints": len(postures),
        "gravity_share": share,
        "stopping_distance_m": stopping_m,
    }
