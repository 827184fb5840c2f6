"""The arm's offline replay in a real browser: robot links, the human, the bubbles.

Drives Debian's Chromium through playwright (``tests/browser.py``). Skips
without a browser; under ``CI=true`` a missing browser fails.
"""

import browser
import numpy as np
import pytest

from msea_drake.scenes.arm.job import MAX_REPLAY_BYTES, write_replay
from msea_drake.scenes.arm.scenario import load_arm_scenario
from msea_drake.systems.bubble_visualizer import STAGE_COLORS_RGB

pytestmark = [pytest.mark.browser, pytest.mark.slow]

DURATION_S = 3.0
LINKS = (
    *(f"/drake/visualizer/panda/panda_link{index}" for index in range(8)),
    "/drake/visualizer/panda/panda_hand",
)
HUMAN = ("/drake/visualizer/human_hand", "/drake/visualizer/human_forearm")
BUBBLES = ("/msea/arm/robot_bubble", "/msea/arm/obstacle_bubble", "/msea/arm/axis")


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    path = tmp_path_factory.mktemp("arm") / "replay.html"
    scenario = load_arm_scenario().with_values({"duration_s": DURATION_S})
    write_replay(scenario, path)
    return path


@pytest.fixture(scope="module")
def page():
    with browser.launch() as launched:
        yield launched


def test_replay_loads_offline_with_the_robot_and_the_human(page, replay, tmp_path):
    assert replay.stat().st_size <= MAX_REPLAY_BYTES
    browser.open_meshcat(page, replay)
    browser.wait_for_paths(page, LINKS + HUMAN + BUBBLES)
    assert browser.wait_for_animation(page) == pytest.approx(DURATION_S, abs=0.1)
    # At 2.45 s MSEA brakes in Stage II toward the hand (tests/test_arm_control.py).
    browser.seek_replay(page, 2.45)
    visible = browser.visible_colors(page, "/msea/arm/robot_bubble")
    assert len(visible) == 1, visible
    np.testing.assert_allclose(visible[0], 255.0 * np.array(STAGE_COLORS_RGB[2]), atol=2)
    png = browser.screenshot(page, tmp_path / "arm.png")
    # Skin (red-dominated) and the robot's white links are on screen.
    assert browser.count_pixels_dominated_by(png, "r", 40) > 100
    assert browser.count_pixels_near(png, (235, 235, 235), tolerance=25) > 100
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
    browser.wait_for_paths(page, LINKS + HUMAN + BUBBLES)
    assert meshcat.GetButtonClicks("Restart") == 0
