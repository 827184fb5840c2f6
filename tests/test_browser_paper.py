"""The paper's Meshcat output in a real browser: the offline replay and the live view.

Drives Debian's Chromium through playwright (``tests/browser.py``). Skips
without a browser; under ``CI=true`` a missing browser fails.

Set ``MSEA_SCREENSHOT_DIR`` to keep the screenshots (the README's picture is
``docs/replay.png``, taken by ``test_replay_shows_scene_and_stage_colours``).
"""

import os
import pathlib
import time

import browser
import numpy as np
import pytest
from pydrake.geometry import Meshcat, MeshcatParams

from msea_drake.systems.bubble_visualizer import STAGE_COLORS_RGB
from msea_drake.viewer import PAUSE_BUTTON, RESTART_BUTTON, SWITCH_BUTTON, LiveViewer

pytestmark = pytest.mark.browser

ROBOT_PATH = "/drake/visualizer/one_dof_robot"
OBSTACLE_PATH = "/drake/visualizer/obstacle"
ROBOT_BUBBLE_PATH = "/msea/robot_bubble"
OBSTACLE_BUBBLE_PATH = "/msea/obstacle_bubble"
SCENE_OBJECTS = (ROBOT_PATH, OBSTACLE_PATH, ROBOT_BUBBLE_PATH, OBSTACLE_BUBBLE_PATH)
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
        png = browser.screenshot(page)
        _assert_scene_colours(png)
        green = browser.count_pixels_dominated_by(png, "g", 40)
        if name == "I":
            # The green Stage I bubbles are on screen (measured ~600 pixels).
            assert green >= GREEN_BUBBLE_PIXELS
            _save(png, "replay.png", tmp_path)
        else:
            # Only the axes triad's thin green line is left (~10 pixels).
            assert green <= OTHER_GREEN_PIXELS
    assert colours["I"] != colours["II"] and colours["I"] != colours["III"]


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
