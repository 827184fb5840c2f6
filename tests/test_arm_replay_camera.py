"""The arm replay's camera frames the first contact (issue 27, section 5).

``msea_drake.scenes.arm.contact_framing``: after the recorded run the camera
looks at the first contact from the side (perpendicular to the contact
normal, and as far as that allows to the arm's reach and the touched part),
with the contact point and the TCP inside the view and not behind the
robot, the person or the table. Pure geometry first, then one short recorded
run of the default Panda scenario (first contact at 1.256 s).
"""

import dataclasses
import math

import numpy as np
import pytest

# The module as contact_camera: contact_framing is also the function it tests.
from msea_drake.scenes.arm import contact_framing as contact_camera
from msea_drake.scenes.arm import scene_framing, visualization
from msea_drake.scenes.arm.contact_framing import (
    CONTACT_MAX_ELEVATION_DEG,
    CONTACT_MIN_ELEVATION_DEG,
    OrientedBoxes,
    blocked,
    contact_cost_matrix,
    contact_framing,
    in_view,
)
from msea_drake.scenes.arm.scenario import load_arm_scenario

#: A contact where the gripper presses down on a hand, the arm reaching
#: along +x from its base: n = -z, a = +x.
CONTACT_M = np.array([0.5, 0.0, 0.3])
NORMAL = np.array([0.0, 0.0, -1.0])
TCP_M = np.array([0.5, 0.0, 0.32])
BASE_M = np.array([0.0, 0.0, 0.32])
#: The rest of a scene that must stay in view: a 1 m box about the contact.
SCENE_M = scene_framing.box_corners(CONTACT_M - 0.5, CONTACT_M + 0.5)


def _box(centre_m, half_m) -> OrientedBoxes:
    """One axis-aligned box."""
    return OrientedBoxes(
        np.array([centre_m], float), np.eye(3)[None], np.full((1, 3), float(half_m))
    )


def _elevation_deg(view) -> float:
    """How far the view looks down (deg)."""
    return math.degrees(math.asin(-view.forward[2]))


def test_blocked_by_a_box_in_between_but_not_by_one_holding_the_point():
    camera = np.zeros(3)
    point = np.array([2.0, 0.0, 0.0])
    assert blocked(camera, [point], _box([1.0, 0.0, 0.0], 0.1))[0]
    assert not blocked(camera, [point], _box([1.0, 0.5, 0.0], 0.1))[0]  # beside the ray
    assert not blocked(camera, [point], _box([3.0, 0.0, 0.0], 0.1))[0]  # behind the point
    assert not blocked(camera, [point], _box([-1.0, 0.0, 0.0], 0.1))[0]  # behind the camera
    # The touching link holds the contact point: it does not hide it.
    assert not blocked(camera, [point], _box([2.05, 0.0, 0.0], 0.1))[0]
    # A rotated box: 45 deg about z, across the ray.
    rotation = np.array([[1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, math.sqrt(2.0)]])
    rotated = OrientedBoxes(
        np.array([[1.0, 0.0, 0.0]]), (rotation / math.sqrt(2.0))[None], np.array([[0.3, 0.01, 0.1]])
    )
    assert blocked(camera, [point], rotated)[0]
    assert not blocked(camera, [point], OrientedBoxes.none())[0]


def test_in_view_is_the_frustum():
    framing = contact_framing(CONTACT_M, NORMAL, TCP_M, BASE_M, SCENE_M)
    view = framing.view
    assert in_view(view, SCENE_M).all()
    behind = view.position_m - view.forward
    far_aside = view.target_m + 10.0 * view.distance_m * view.right
    assert not in_view(view, [behind, far_aside]).any()


def test_without_a_part_axis_the_ideal_is_perpendicular_to_the_normal_and_the_reach():
    ideal = np.linalg.eigh(contact_cost_matrix(NORMAL, TCP_M, BASE_M))[1][:, 0]
    np.testing.assert_allclose(abs(ideal @ np.array([0.0, 1.0, 0.0])), 1.0, atol=1e-9)


def test_the_contact_is_seen_broadside_with_both_points_in_view():
    view = contact_framing(CONTACT_M, NORMAL, TCP_M, BASE_M, SCENE_M).view
    assert in_view(view, [CONTACT_M, TCP_M]).all()
    # Along +-y (perpendicular to n and a), tilted down by the band's least
    # elevation: the gap between the gripper and the hand is seen edge-on.
    assert abs(view.forward @ np.array([1.0, 0.0, 0.0])) < 1e-6
    assert abs(view.forward @ NORMAL) == pytest.approx(
        math.sin(math.radians(CONTACT_MIN_ELEVATION_DEG))
    )
    # A part lying diagonally, at 45 deg between x and y: the view turns
    # away from its axis, to see it more broadside (between the two axes'
    # normals: azimuth 112.5 deg, or -67.5 deg).
    axis = np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0)
    turned = contact_framing(CONTACT_M, NORMAL, TCP_M, BASE_M, SCENE_M, part_axis=axis).view
    assert abs(view.forward @ axis) == pytest.approx(
        math.cos(math.radians(CONTACT_MIN_ELEVATION_DEG)) / math.sqrt(2.0)
    )
    assert abs(turned.forward @ axis) < 0.6 * abs(view.forward @ axis)
    assert in_view(turned, [CONTACT_M, TCP_M]).all()


def test_a_box_in_the_way_turns_the_camera_to_the_other_side():
    first = contact_framing(CONTACT_M, NORMAL, TCP_M, BASE_M, SCENE_M).view
    towards = (first.position_m - CONTACT_M) / np.linalg.norm(first.position_m - CONTACT_M)
    wall = _box(CONTACT_M + 0.4 * towards, 0.15)
    assert blocked(first.position_m, [CONTACT_M, TCP_M], wall).all()
    second = contact_framing(CONTACT_M, NORMAL, TCP_M, BASE_M, SCENE_M, boxes=wall).view
    assert not blocked(second.position_m, [CONTACT_M, TCP_M], wall).any()
    assert in_view(second, [CONTACT_M, TCP_M]).all()
    assert (second.position_m - CONTACT_M) @ towards < 0.0  # the other side
    for view in (first, second):
        elevation = _elevation_deg(view)
        assert CONTACT_MIN_ELEVATION_DEG - 1e-9 <= elevation <= CONTACT_MAX_ELEVATION_DEG + 1e-9


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """One recorded 1.4 s MSEA replay: the views set and the first contact found."""
    from msea_drake.scenes.arm.replay import write_replay

    scenario = load_arm_scenario().with_values({"duration_s": 1.4})
    found, views = {}, []
    find, frame = contact_camera.frame_first_contact, scene_framing.frame_view

    def spy_find(built, log, config, meshcat):
        found.update(built=built, log=log, config=config)
        found["result"] = find(built, log, config, meshcat)
        return found["result"]

    def spy_frame(meshcat, view):
        views.append(view)
        frame(meshcat, view)

    path = tmp_path_factory.mktemp("replay") / "replay.html"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(contact_camera, "frame_first_contact", spy_find)
        # Each module that sets a camera holds its own name for frame_view:
        # the scene's (when the diagram is built) and the contact's.
        patch.setattr(visualization, "frame_view", spy_frame)
        patch.setattr(contact_camera, "frame_view", spy_frame)
        write_replay(scenario, path)
    return scenario, path, found, views


@pytest.mark.slow
def test_the_replay_opens_on_the_first_contact(recorded):
    from msea_drake.scenes.arm.contact_pairs import closest_contact_pair

    scenario, path, found, views = recorded
    assert path.stat().st_size > 100_000
    built, log = found["built"], found["log"]
    contact, framing = found["result"]
    # The logged first contact: the first tick with contact force.
    assert contact.time_s == pytest.approx(float(log.time_s[np.argmax(log.contact_force_N > 0)]))
    assert 1.0 < contact.time_s < 1.4
    pair = closest_contact_pair(built, log.plant_state[:, contact.tick], contact.obstacle_index)
    assert abs(pair.distance_m) < 2e-3
    tcp = np.array([log.task[f"tcp_{axis}_m"][contact.tick] for axis in "xyz"])
    np.testing.assert_allclose(contact.tcp_m, tcp)
    # The replay's last camera is the contact's (the first one, the scene's,
    # was set when the diagram was built).
    assert len(views) == 2 and views[-1] is framing.view
    view = framing.view
    assert in_view(view, [contact.point_m, contact.tcp_m]).all()
    boxes = contact_camera.scene_boxes(built, log.plant_state[:, contact.tick])
    assert len(boxes.centres_m) >= 14 + 2  # the Panda's capsules and the person's
    assert not blocked(view.position_m, [contact.point_m, contact.tcp_m], boxes).any()
    # The robot and the person stay in view, and the legend.
    points, _ = scene_framing.scene_basis(
        scenario.reference, found["config"], built.scene.arm.plant, built.scene.arm.robot_model
    )
    assert in_view(view, points).all()
    pose, width = framing.legend_pose, framing.legend_width_m
    assert in_view(view, [pose.translation(), pose.multiply([width, 0.0, 0.0])]).all()
    # Not the view of the scene alone: that one was chosen before the run.
    assert not np.allclose(views[0].forward, view.forward)


@pytest.mark.slow
def test_a_run_without_contact_keeps_the_scenes_camera(recorded):
    _, _, found, _ = recorded
    log = found["log"]
    untouched = dataclasses.replace(log, human_forces_N=np.zeros_like(log.human_forces_N))
    assert contact_camera.first_contact(found["built"], untouched) is None
    assert contact_camera.first_contact_framing(found["built"], untouched, found["config"]) is None


@pytest.mark.slow
def test_replay_framing_is_the_camera_the_replay_opens_on(recorded):
    from msea_drake.scenes.arm.replay import replay_framing

    scenario, _, found, views = recorded
    framing = replay_framing(scenario)
    np.testing.assert_allclose(framing.view.position_m, views[-1].position_m, atol=1e-9)
    np.testing.assert_allclose(framing.view.target_m, views[-1].target_m, atol=1e-9)
    assert framing.legend_width_m == pytest.approx(found["result"][1].legend_width_m)
