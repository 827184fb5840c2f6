"""The paper's Meshcat output in a real browser: the offline replay and the live view.

Drives Debian's Chromium through playwright (``tests/browser.py``). Skips
without a browser; under ``CI=true`` a missing browser fails.

Set ``MSEA_SCREENSHOT_DIR`` to keep the screenshots (the README's picture is
``docs/replay.png``, taken by ``test_replay_shows_scene_and_stage_colours``:
``MSEA_SCREENSHOT_DIR=docs pytest tests/test_browser_paper.py -k stage_colours``).
"""

import os
import pathlib
import time

import browser
import numpy as np
import pytest
from pydrake.geometry import Meshcat, MeshcatParams

from msea_drake.scenes.slider.viewer import (
    NOTICE_PATH,
    PAUSE_BUTTON,
    RESTART_BUTTON,
    SLIDERS,
    SWITCH_BUTTON,
    LiveViewer,
)
from msea_drake.systems.bubble_visualizer import STAGE_COLORS_RGB

pytestmark = pytest.mark.browser

ROBOT_PATH = "/drake/visualizer/slider_robot"
OBSTACLE_PATH = "/drake/visualizer/obstacle"
ROBOT_BUBBLE_PATH = "/msea/robot_bubble"
OBSTACLE_BUBBLE_PATH = "/msea/obstacle_bubble"
LEGEND_PATH = "/msea/legend"
SCENE_OBJECTS = (ROBOT_PATH, OBSTACLE_PATH, ROBOT_BUBBLE_PATH, OBSTACLE_BUBBLE_PATH, LEGEND_PATH)
VIEWPORT_PX = (800, 600)
# A hue lead (0-255) that the grey-blue background never reaches (its channels
# differ by < 20) but the lit objects do.
HUE_MARGIN = 60
# Pixels of a clearly visible object in an 800 x 600 frame.
MIN_OBJECT_PIXELS = 150
# Green-dominated pixels with the Stage I bubbles in view, and the most that
# the rest of the scene (the origin's axes triad) shows.
GREEN_BUBBLE_PIXELS = 200
OTHER_GREEN_PIXELS = 50


@pytest.fixture(scope="module")
def page():
    with browser.launch() as launched:
        yield launched


def _save(png: bytes, name: str, tmp_path: pathlib.Path) -> None:
    folder = pathlib.Path(os.environ.get("MSEA_SCREENSHOT_DIR", tmp_path))
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_bytes(png)


def _rgb255(stage: int) -> np.ndarray:
    return 255.0 * np.array(STAGE_COLORS_RGB[stage])


def _middle_of_first(stage_intervals, name):
    item = next(item for item in stage_intervals if item["stage"] == name)
    return 0.5 * (item["start_s"] + item["end_s"])


def _assert_scene_colours(png: bytes) -> None:
    # Robot sphere (blue), obstacle cube (orange: red-dominated).
    assert browser.count_pixels_dominated_by(png, "b", HUE_MARGIN) >= MIN_OBJECT_PIXELS
    assert browser.count_pixels_dominated_by(png, "r", HUE_MARGIN) >= MIN_OBJECT_PIXELS


def test_replay_shows_scene_and_stage_colours(page, paper_result, tmp_path):
    out_dir, result = paper_result
    stages = result.summary["controllers"]["MSEA"]["stage_intervals"]
    browser.open_meshcat(page, out_dir / "replay.html")
    browser.wait_for_paths(page, SCENE_OBJECTS)
    duration_s = browser.wait_for_animation(page)
    assert duration_s == pytest.approx(result.summary["controllers"]["MSEA"]["sim_time_s"], abs=0.1)

    colours = {}
    for name, stage in (("I", 1), ("II", 2), ("III", 3)):
        browser.seek_replay(page, _middle_of_first(stages, name))
        visible = browser.visible_colors(page, ROBOT_BUBBLE_PATH)
        assert len(visible) == 1, (name, visible)
        # Drake sends 8-bit channels (rounded down): +-2 of the palette.
        np.testing.assert_allclose(visible[0], _rgb255(stage), atol=2)
        colours[name] = visible[0]
        if name == "I":
            _save(browser.screenshot(page), "replay.png", tmp_path)
        # The legend shows every stage colour: hide it to count the bubbles'.
        browser.set_visible(page, LEGEND_PATH, False)
        png = browser.screenshot(page)
        browser.set_visible(page, LEGEND_PATH, True)
        _assert_scene_colours(png)
        green = browser.count_pixels_dominated_by(png, "g", 40)
        if name == "I":
            # The green Stage I bubbles are on screen (measured ~900 pixels).
            assert green >= GREEN_BUBBLE_PIXELS
        else:
            # Only the axes triad's thin green line is left (~10 pixels).
            assert green <= OTHER_GREEN_PIXELS
    assert colours["I"] != colours["II"] and colours["I"] != colours["III"]


def _on_screen(box, margin=0.0) -> bool:
    left, top, right, bottom = box
    return left >= margin and top >= margin and right <= 1 - margin and bottom <= 1 - margin


def _assert_legend_shown(page) -> None:
    box = browser.screen_box(page, LEGEND_PATH)
    assert box is not None and _on_screen(box), box
    png = browser.screenshot(page)
    light, dark = browser.legend_pixels(png, box)
    area = (box[2] - box[0]) * (box[3] - box[1]) * VIEWPORT_PX[0] * VIEWPORT_PX[1]
    # Measured: the card covers ~90 % of its box, the text ~2000 pixels.
    assert light >= 0.5 * area, (light, area)
    assert dark >= 500, dark


def test_replay_frames_the_scene_and_shows_the_legend(page, paper_result):
    """The camera frames the action; the legend is on screen and legible."""
    out_dir, result = paper_result
    stages = result.summary["controllers"]["MSEA"]["stage_intervals"]
    browser.open_meshcat(page, out_dir / "replay.html")
    browser.wait_for_paths(page, SCENE_OBJECTS)
    browser.wait_for_animation(page)
    browser.seek_replay(page, _middle_of_first(stages, "I"))
    robot = browser.screen_box(page, ROBOT_PATH)
    obstacle = browser.screen_box(page, OBSTACLE_PATH)
    legend = browser.screen_box(page, LEGEND_PATH)
    for box in (robot, obstacle, legend):
        assert _on_screen(box), box
    # Each body (1 m tall) is a clearly visible object: >= 15 % of the frame
    # height (measured ~21 %); together they span >= 35 % of its width.
    for box in (robot, obstacle):
        assert box[3] - box[1] >= 0.15, box
    assert max(robot[2], obstacle[2]) - min(robot[0], obstacle[0]) >= 0.35
    # No empty band: the scene reaches into the top and bottom thirds.
    top = min(box[1] for box in (robot, obstacle, legend))
    bottom = max(box[3] for box in (robot, obstacle, legend))
    assert top <= 0.33 and bottom >= 0.67, (top, bottom)
    _assert_legend_shown(page)
    # Negative control: without the legend the same check fails.
    browser.set_visible(page, LEGEND_PATH, False)
    with pytest.raises(AssertionError):
        _assert_legend_shown(page)
    browser.set_visible(page, LEGEND_PATH, True)

    # The extremes of the run stay in the frame: the robot at its leftmost,
    # the obstacle at its rightmost position.
    log = result.logs["MSEA"]
    for path, index in (
        (ROBOT_PATH, int(np.argmin(log.robot_position_m))),
        (OBSTACLE_PATH, int(np.argmax(log.obstacle_position_m))),
    ):
        browser.seek_replay(page, float(log.time_s[index]))
        assert _on_screen(browser.screen_box(page, path)), path


def test_empty_scene_fails_the_same_checks(page, tmp_path):
    """Negative control: a Meshcat page without our diagram fails the checks."""
    empty = Meshcat(MeshcatParams(host="localhost", port=0))
    (tmp_path / "empty.html").write_text(empty.StaticHtml())
    browser.open_meshcat(page, tmp_path / "empty.html")
    with pytest.raises(browser.MissingScenePathsError) as failure:
        browser.wait_for_paths(page, SCENE_OBJECTS, timeout_s=2.0)
    assert set(failure.value.missing) == set(SCENE_OBJECTS)
    png = browser.screenshot(page)
    with pytest.raises(AssertionError):
        _assert_scene_colours(png)


def _click(page, label: str) -> None:
    """Clicks a button of Meshcat's control panel (screenshots hide the panel)."""
    browser.set_controls_visible(page, True)
    opener = page.get_by_text("Open Controls", exact=True)
    if opener.count() and opener.is_visible():
        opener.click(timeout=5000)
    page.get_by_text(label, exact=True).click(timeout=5000)
    browser.wait_for_frames(page, 2)


def _wait_for_slider(viewer, label: str, expected: float, timeout_s: float = 5.0) -> None:
    """Waits until the server has received a slider value typed in the page."""
    deadline = time.monotonic() + timeout_s
    while viewer.meshcat.GetSliderValue(label) != expected:
        if time.monotonic() > deadline:
            raise AssertionError(
                f"slider {label!r} is {viewer.meshcat.GetSliderValue(label)}, not {expected}"
            )
        time.sleep(0.02)


def _wait_for_clicks(viewer, label: str, expected: int, timeout_s: float = 5.0) -> None:
    """Waits until the server has received ``expected`` clicks of a button."""
    deadline = time.monotonic() + timeout_s
    while viewer.meshcat.GetButtonClicks(label) < expected:
        if time.monotonic() > deadline:
            raise AssertionError(f"button {label!r} not received by the server")
        time.sleep(0.02)


def test_live_view_scene_controls_and_restart(page, paper_scenario, tmp_path):
    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    viewer = LiveViewer(
        paper_scenario, meshcat=meshcat, realtime_rate=0.0, chunk_s=0.1, printer=lambda *_: None
    )
    while viewer.simulator.get_context().get_time() < 0.5:  # Stage I
        viewer.step()
    browser.open_meshcat(page, viewer.url)
    browser.wait_for_paths(page, SCENE_OBJECTS)
    _assert_legend_shown(page)
    assert _on_screen(browser.screen_box(page, ROBOT_PATH))
    # Every control-panel label fits on one line (a wrapped one is cut off).
    layout = browser.control_label_layout(page)
    for spec in SLIDERS:
        width, height, box = layout[spec.label]
        assert height < 20 and width <= box, (spec.label, layout[spec.label])
    visible = browser.visible_colors(page, ROBOT_BUBBLE_PATH)
    np.testing.assert_allclose(visible[0], _rgb255(1), atol=2)
    png = browser.screenshot(page)
    _assert_scene_colours(png)
    assert browser.count_pixels_dominated_by(png, "g", 40) >= GREEN_BUBBLE_PIXELS
    _save(png, "live.png", tmp_path)

    # Run into Stage II/III: the live bubble changes colour.
    while viewer.simulator.get_context().get_time() < 1.6:
        viewer.step()
    browser.wait_for_frames(page, 3)
    assert browser.visible_colors(page, ROBOT_BUBBLE_PATH)[0] != visible[0]

    # A refused combination typed in the page is reported there and the
    # sliders go back to the accepted values.
    browser.type_slider_value(page, "E_SAFE [J]", "4")  # valid: 4 < E_max = 10
    _wait_for_slider(viewer, "E_SAFE [J]", 4.0)
    viewer.step()
    assert viewer.notice is None
    browser.type_slider_value(page, "E_max [J]", "3")  # refused: E_max <= E_SAFE
    _wait_for_slider(viewer, "E_max [J]", 3.0)
    viewer.step()
    assert viewer.notice is not None and "refused" in viewer.notice
    assert "max_energy_J" in viewer.notice
    assert meshcat.GetSliderValue("E_max [J]") == 10.0
    assert viewer.accepted_values["msea.safe_energy_J"] == 4.0
    browser.wait_for_paths(page, [NOTICE_PATH])
    assert browser.object_color_and_visibility(page, NOTICE_PATH)["effective_visible"]
    assert _on_screen(browser.screen_box(page, NOTICE_PATH))
    assert float(browser.slider_text(page, "E_max [J]")) == 10.0
    _save(browser.screenshot(page, hide_controls=False), "live_refused.png", tmp_path)
    # A typed value beyond the slider's range is clamped by the browser; the
    # viewer says so instead of taking it silently.
    browser.type_slider_value(page, "Stage I k [N/m]", "5000")
    _wait_for_slider(viewer, "Stage I k [N/m]", 1000.0)
    viewer.step()
    assert "clamped" in viewer.notice and "Stage I k" in viewer.notice
    assert viewer.accepted_values["msea.free_motion_stiffness_N_per_m"] == 1000.0
    # Back to valid values inside the ranges: the notice goes away.
    for label, value in (("E_SAFE [J]", 1.0), ("Stage I k [N/m]", 400.0)):
        meshcat.SetSliderValue(label, value)
    viewer.step()
    assert viewer.notice is None
    browser.wait_for_frames(page, 3)
    assert NOTICE_PATH not in browser.scene_paths(page)

    # A slider takes effect at the next restart, a click in the page restarts.
    meshcat.SetSliderValue("E_max [J]", 20.0)
    _click(page, RESTART_BUTTON)
    _wait_for_clicks(viewer, RESTART_BUTTON, 1)
    restarts = viewer.restarts
    viewer.step()
    assert viewer.restarts == restarts + 1
    assert viewer.scenario.msea.max_energy_J == 20.0
    assert viewer.simulator.get_context().get_time() <= 0.1 + 1e-9

    # Switch controller: MSEA -> IC, and the bubbles turn "no stage" grey-blue.
    _click(page, SWITCH_BUTTON)
    _wait_for_clicks(viewer, SWITCH_BUTTON, 1)
    viewer.step()
    assert viewer.controller == "IC"
    viewer.step()
    browser.wait_for_frames(page, 3)
    np.testing.assert_allclose(
        browser.visible_colors(page, ROBOT_BUBBLE_PATH)[0], _rgb255(0), atol=2
    )

    # Pause: time stands still until resumed.
    _click(page, PAUSE_BUTTON)
    _wait_for_clicks(viewer, PAUSE_BUTTON, 1)
    viewer.step()
    paused_at = viewer.simulator.get_context().get_time()
    viewer.step()
    assert viewer.paused
    assert viewer.simulator.get_context().get_time() == paused_at
