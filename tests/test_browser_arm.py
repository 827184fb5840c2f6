"""The arm's offline replay and live view in a real browser.

Drives Debian's Chromium through playwright (``tests/browser.py``). Skips
without a browser; under ``CI=true`` a missing browser fails.

For the Panda (``arm.yaml``) and the whole-body person
(``arm_whole_body.yaml``): the robot links, every part of the person
(skin-coloured), the bubbles and the legend are in the scene; the camera is
the one ``msea_drake.scenes.arm.scene_framing`` computes from the scene; in
a screenshot the robot and the person fill a good part of the frame, the
person is not hidden, and the legend is legible. The whole-body case is
skipped while its scenario file is missing or does not load (under
``CI=true`` a file that exists but fails to load fails).

For the xArm7 (``arm_xarm7.yaml``, STL visuals, which the page cannot draw
as they are: the loader converts them to OBJ, msea_drake.robots.visual_meshes):
every link with a visual is drawn in its replay, and the page raises no error.

Set ``MSEA_SCREENSHOT_DIR`` to keep the screenshots (the README's picture is
``docs/arm_replay.png``: ``MSEA_SCREENSHOT_DIR=docs pytest
tests/test_browser_arm.py -k 'frames and not whole'``).
"""

import os
import pathlib

import browser
import numpy as np
import pytest

from msea_drake.config import ScenarioError
from msea_drake.scenes.arm.diagram import scene_config
from msea_drake.scenes.arm.job import MAX_REPLAY_BYTES, write_replay
from msea_drake.scenes.arm.replay import replay_framing
from msea_drake.scenes.arm.scenario import load_arm_scenario
from msea_drake.scenes.arm.visualization import scenario_framing
from msea_drake.systems.bubble_visualizer import STAGE_COLORS_RGB

pytestmark = [pytest.mark.browser, pytest.mark.slow]

SCENARIOS = pathlib.Path(__file__).resolve().parents[1] / "msea_drake" / "scenarios"
DURATION_S = 3.0
#: At 2.45 s MSEA brakes in Stage II toward the hand (tests/test_arm_control.py).
STAGE_II_S = 2.45
LINKS = (
    *(f"/drake/visualizer/panda/panda_link{index}" for index in range(8)),
    "/drake/visualizer/panda/panda_hand",
)
BUBBLES = ("/msea/arm/robot_bubble", "/msea/arm/obstacle_bubble", "/msea/arm/axis")
LEGEND = "/msea/arm/legend"
ROBOT = "/drake/visualizer/panda"
#: Everything but the robot and the person, hidden to measure those two.
NOT_ROBOT_OR_PERSON = ("/drake/visualizer/table", "/drake/contact_forces", "/msea")
#: The person's material (msea_drake/humans/scene.py: rgba 0.93 0.72 0.6), 0-255.
SKIN_RGB = (237, 184, 153)
#: A pixel belongs to the scene when it differs from the empty frame's by more.
SCENE_PIXEL_DELTA = 12
VIEWPORT_PX = (800, 600)


def _load(name: str):
    """The scenario at 3 s; the whole-body one skipped until its file loads."""
    path = SCENARIOS / f"{name}.yaml"
    if name == "arm_whole_body":
        if not path.exists():
            pytest.skip(f"{path.name} does not exist yet (People as data, part 2)")
        try:
            return load_arm_scenario(path).with_values({"duration_s": DURATION_S})
        except (ScenarioError, ValueError) as error:
            if os.environ.get("CI") == "true":
                raise
            pytest.skip(f"{path.name} exists but does not load yet: {error}")
    return load_arm_scenario(path).with_values({"duration_s": DURATION_S})


@pytest.fixture(scope="module", params=["arm", "arm_whole_body"])
def replay(request, tmp_path_factory):
    """(name, scenario, replay.html) per scenario."""
    scenario = _load(request.param)
    path = tmp_path_factory.mktemp(request.param) / "replay.html"
    write_replay(scenario, path)
    return request.param, scenario, path


@pytest.fixture(scope="module")
def page():
    with browser.launch() as launched:
        yield launched


def _save(png: bytes, name: str, tmp_path: pathlib.Path) -> None:
    folder = pathlib.Path(os.environ.get("MSEA_SCREENSHOT_DIR", tmp_path))
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_bytes(png)


def _person_paths(scenario) -> list[str]:
    return [f"/drake/visualizer/human_{part.name}" for part in scene_config(scenario).scene.parts]


def _three(point_m) -> np.ndarray:
    """Drake's z-up world (x, y, z) in Meshcat's y-up three.js world: (x, z, -y)."""
    x, y, z = point_m
    return np.array([x, z, -y])


def _with_hidden(page, paths, action):
    """Runs ``action()`` with ``paths`` hidden in the page, then shows them again."""
    present = [path for path in paths if not browser.missing_paths(page, [path])]
    for path in present:
        browser.set_visible(page, path, False)
    try:
        return action()
    finally:
        for path in present:
            browser.set_visible(page, path, True)


def _frame(page, hidden: list[str]) -> np.ndarray:
    """A screenshot (H, W, 3) with ``hidden`` hidden in the page."""
    return browser.image_rgb(_with_hidden(page, hidden, lambda: browser.screenshot(page)))


def _differs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(H, W) booleans: the pixels where two frames differ by > SCENE_PIXEL_DELTA."""
    return np.abs(a.astype(int) - b.astype(int)).max(axis=-1) > SCENE_PIXEL_DELTA


def _box_fraction(mask: np.ndarray) -> tuple[float, float]:
    """(width, height) of the mask's bounding box as fractions of the frame."""
    rows, columns = np.nonzero(mask)
    if rows.size == 0:
        return 0.0, 0.0
    height, width = mask.shape
    return (columns.max() - columns.min() + 1) / width, (rows.max() - rows.min() + 1) / height


def _on_screen(box) -> bool:
    left, top, right, bottom = box
    return left >= 0.0 and top >= 0.0 and right <= 1.0 and bottom <= 1.0


def _assert_legend_shown(page) -> None:
    box = browser.screen_box(page, LEGEND)
    assert box is not None and _on_screen(box), box
    light, dark = browser.legend_pixels(browser.screenshot(page), box)
    area = (box[2] - box[0]) * (box[3] - box[1]) * VIEWPORT_PX[0] * VIEWPORT_PX[1]
    # Measured: the card covers most of its box; the small antialiased text
    # has ~90 pixels darker than 60 (none without the legend).
    assert light >= 0.5 * area, (light, area)
    assert dark >= 40, dark


def test_replay_frames_the_robot_and_the_person(page, replay, tmp_path):
    name, scenario, path = replay
    person = _person_paths(scenario)
    assert path.stat().st_size <= MAX_REPLAY_BYTES
    browser.open_meshcat(page, path)
    browser.wait_for_paths(page, LINKS + tuple(person) + BUBBLES + (LEGEND,))
    assert browser.wait_for_animation(page) == pytest.approx(DURATION_S, abs=0.1)
    browser.seek_replay(page, STAGE_II_S)

    # The camera is the replay's framing: the first contact's view, computed
    # from the run's geometry (a recording's static scene holds it):
    # position, orbit target and field of view.
    view = replay_framing(scenario).view
    camera = page.evaluate(
        """() => {
          viewer.camera.updateMatrixWorld(true);
          const p = viewer.camera.position.clone();
          viewer.camera.getWorldPosition(p);
          return [p.toArray(), viewer.controls.target.toArray(), viewer.camera.fov];
        }"""
    )
    np.testing.assert_allclose(camera[0], _three(view.position_m), atol=1e-3)
    np.testing.assert_allclose(camera[1], _three(view.target_m), atol=1e-3)
    assert camera[2] == pytest.approx(view.fov_deg)
    assert not browser.object_color_and_visibility(page, "/Grid")["effective_visible"]

    # Every part of the person is skin-coloured and opaque.
    for part in person:
        state = browser.object_color_and_visibility(page, part)
        assert state["effective_visible"], part
        for material in state["materials"]:
            np.testing.assert_allclose(material["rgb"], SKIN_RGB, atol=2)
            assert material["opacity"] == pytest.approx(1.0)

    png = browser.screenshot(page)
    _save(png, f"{name}_replay.png", tmp_path)
    if name == "arm":
        visible = browser.visible_colors(page, "/msea/arm/robot_bubble")
        assert len(visible) == 1, visible
        np.testing.assert_allclose(visible[0], 255.0 * np.array(STAGE_COLORS_RGB[2]), atol=2)
    # Skin (red-dominated) and the robot's white links are on screen.
    assert browser.count_pixels_dominated_by(png, "r", 40) > 100
    assert browser.count_pixels_near(png, (235, 235, 235), tolerance=25) > 100

    # The robot and the person fill the frame: their pixels (the frame with
    # only them shown, less the empty frame) span most of it, and the
    # person alone is a clearly visible object, in view and not hidden.
    every = [ROBOT, *person, *NOT_ROBOT_OR_PERSON]
    empty = _frame(page, every)  # Meshcat's background gradient
    both_frame = _frame(page, list(NOT_ROBOT_OR_PERSON))
    alone_frame = _frame(page, [ROBOT, *NOT_ROBOT_OR_PERSON])
    both = _differs(both_frame, empty)
    alone = _differs(alone_frame, empty)
    width, height = _box_fraction(both)
    fraction = float(np.mean(both))
    # The person's pixels that the robot does not cover (same colour with
    # and without the robot).
    seen = alone & ~_differs(both_frame, alone_frame)
    seen_fraction = np.count_nonzero(seen) / max(np.count_nonzero(alone), 1)
    person_width, person_height = _box_fraction(alone)
    print(
        f"{name}: robot + person box {width:.2f} x {height:.2f} of the frame, "
        f"{fraction:.1%} of the pixels; person box {person_width:.2f} x {person_height:.2f}, "
        f"{np.mean(alone):.1%} of the pixels, {seen_fraction:.0%} of them not behind the robot"
    )
    # Measured at 2.45 s: arm 0.34 x 0.53 of the frame (7.4 % of the pixels;
    # the Panda seen from the front), the whole body 0.58 x 0.66 (14.8 %).
    assert width >= 0.3 and height >= 0.45, (width, height)
    assert fraction >= 0.05, fraction
    assert max(person_width, person_height) >= 0.2, (person_width, person_height)
    assert seen_fraction >= 0.7, seen_fraction
    for part in person:
        box = browser.screen_box(page, part)
        assert box is not None and _on_screen(box), (part, box)
    assert _on_screen(browser.screen_box(page, ROBOT))

    _assert_legend_shown(page)
    # Negative control: without the legend the same check fails.
    browser.set_visible(page, LEGEND, False)
    with pytest.raises(AssertionError):
        _assert_legend_shown(page)
    browser.set_visible(page, LEGEND, True)
    assert not browser.page_errors(page)


def test_live_view_shows_the_arm_bubbles_and_controls(page):
    from pydrake.geometry import Meshcat, MeshcatParams

    from msea_drake.scenes.arm.viewer import ArmLiveViewer

    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    scenario = load_arm_scenario().with_values({"duration_s": 0.5})
    viewer = ArmLiveViewer(scenario, "MSEA", meshcat=meshcat, realtime_rate=0.0)
    viewer.run(max_wall_s=4.0, printer=lambda *_: None)
    assert viewer.runs >= 1
    browser.open_meshcat(page, meshcat.web_url())
    browser.wait_for_paths(page, LINKS + tuple(_person_paths(scenario)) + BUBBLES + (LEGEND,))
    assert meshcat.GetButtonClicks("Restart") == 0
    # The live page has the replay's camera.
    target = page.evaluate("() => viewer.controls.target.toArray()")
    np.testing.assert_allclose(target, _three(scenario_framing(scenario).view.target_m), atol=1e-3)
    _assert_legend_shown(page)


def test_camera_replay_shows_one_point_cloud_at_a_time(page, tmp_path):
    """The depth camera's replay (0.3 s, 160x120): frustum and per-frame clouds."""
    from test_depth_camera import require_egl

    require_egl()
    scenario = load_arm_scenario("arm_depth_camera").with_values(
        {"duration_s": 0.3, "sensor.camera.width_px": 160, "sensor.camera.height_px": 120}
    )
    path = write_replay(scenario, tmp_path / "replay.html")
    frames = [f"/msea/camera/cloud/frame_{ms:07d}" for ms in (0, 32, 65, 98)]
    browser.open_meshcat(page, path)
    browser.wait_for_paths(page, ["/msea/camera/frustum", *frames])
    browser.wait_for_animation(page)
    # Visualizers publish every 1/32 s: the frame captured at 32 ms is drawn
    # at 62.5 ms, the one of 65 ms at 93.75 ms; in between the first alone
    # is shown.
    browser.seek_replay(page, 0.08)
    shown = [
        frame
        for frame in frames
        if browser.object_color_and_visibility(page, frame)["effective_visible"]
    ]
    assert shown == [frames[1]], shown
    assert browser.object_color_and_visibility(page, "/msea/camera/frustum")["effective_visible"]
    assert not browser.page_errors(page)


def test_the_xarm7s_links_are_drawn_in_its_replay(page, tmp_path):
    """Its STL visuals made the page fail ("First argument to DataView
    constructor must be an ArrayBuffer") and the robot invisible."""
    import xml.etree.ElementTree as ElementTree

    from pydrake.multibody.plant import MultibodyPlant
    from test_robots import require_robot_data

    from msea_drake.robots.model import add_robot_model, resolve_model_path

    require_robot_data()
    scenario = load_arm_scenario("arm_xarm7").with_values({"duration_s": 0.3})
    plant = MultibodyPlant(0.0)
    robot = plant.GetModelInstanceName(add_robot_model(plant, scenario.robot))
    model = ElementTree.parse(resolve_model_path(scenario.robot.model)).getroot()
    links = [
        f"/drake/visualizer/{robot}/{link.get('name')}"
        for link in model.iter("link")
        if link.find("visual/geometry/mesh") is not None
    ]
    assert len(links) == 8  # the base and the seven links
    path = write_replay(scenario, tmp_path / "replay.html")
    browser.open_meshcat(page, path)
    browser.wait_for_paths(page, links)
    browser.wait_for_animation(page)
    # Each link's geometry is drawn (a mesh that failed to load has none) and
    # lies in view.
    for link in links:
        box = browser.screen_box(page, link)
        assert box is not None and _on_screen(box), (link, box)
    png = browser.screenshot(page)
    _save(png, "arm_xarm7_replay.png", tmp_path)
    # The links' white (the model's material "White") is on screen.
    assert browser.count_pixels_near(png, (235, 235, 235), tolerance=25) > 2000
    assert not browser.page_errors(page)
