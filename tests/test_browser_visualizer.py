"""Tests of BubbleVisualizer: Meshcat calls (fake Meshcat) and a real headless browser.

The browser tests record a 1 s run whose stage goes I -> II -> III, publish the
recording, and check the live page and the offline ``StaticHtml`` replay in
Debian Chromium (``tests/browser.py``). They skip without a browser, and fail
under ``CI=true``.
"""

import dataclasses
import json
import math
import re

import browser
import numpy as np
import pytest
from pydrake.common.eigen_geometry import Quaternion
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from msea_drake.systems.bubble_visualizer import (
    OBSTACLE_BUBBLE,
    ROBOT_BUBBLE,
    STAGE_COLORS_RGB,
    BubbleVisualizer,
    BubbleVisualizerParams,
    quaternion_from_axis_to,
    stage_child_name,
    stage_index_from_input,
)

# The 1 s scenario: knots of piecewise-linear inputs; the stage is held
# (zero-order hold) at 1 on [0, 0.35), 2 on [0.35, 0.7), 3 on [0.7, 1].
KNOT_TIMES_S = [0.0, 0.35, 0.7, 1.0]
LINEAR_INPUTS = {
    "robot_position_m": [0.0, 0.5, 0.8, 0.9],
    "obstacle_position_m": [1.6, 1.4, 1.2, 1.1],
    "braking_distance_m": [0.3, 0.5, 0.2, 0.0],
    "obstacle_bubble_m": [0.1, 0.15, 0.1, 0.1],
    "tank_energy_J": [12.5, 12.5, 9.0, 6.0],
    "total_energy_J": [2.0, 8.0, 6.0, 4.0],
    "interaction_force_N": [0.0, 0.0, -40.0, -60.0],
}
STAGE_KNOTS = [1.0, 2.0, 3.0, 3.0]
STAGE_I_TIME_S = 0.1
STAGE_II_TIME_S = 0.5
STAGE_III_TIME_S = 0.9
RUN_LENGTH_S = 1.0
# Bars in view of Meshcat's default camera (which looks at the origin).
TEST_PARAMS = BubbleVisualizerParams(indicator_origin_m=(-0.6, 0.0, 0.0))


def _linear_input(name: str, time_s: float) -> float:
    return float(np.interp(time_s, KNOT_TIMES_S, LINEAR_INPUTS[name]))


def _rgb255(stage_index: int) -> np.ndarray:
    return 255.0 * np.array(STAGE_COLORS_RGB[stage_index])


def _is_only_stage_colour(visible_colours, stage_index: int) -> bool:
    """True if exactly one material is visible and it has the stage's colour.

    The page reports 0-255 sRGB from three.js ``getHex()``; Drake quantises each
    Rgba channel to 8 bits on the way (0.1 -> 25, truncated), hence 1 unit of
    tolerance. The stage colours differ by >= 100 units in some channel.
    """
    return len(visible_colours) == 1 and bool(
        np.all(np.abs(np.array(visible_colours[0]) - _rgb255(stage_index)) <= 1.0)
    )


def build_diagram(meshcat, params=TEST_PARAMS):
    """A diagram of BubbleVisualizer fed by trajectory sources (no plant)."""
    builder = DiagramBuilder()
    visualizer = builder.AddSystem(BubbleVisualizer(meshcat, params))
    names = list(LINEAR_INPUTS)
    linear = builder.AddSystem(
        TrajectorySource(
            PiecewisePolynomial.FirstOrderHold(
                KNOT_TIMES_S, np.array([LINEAR_INPUTS[name] for name in names])
            )
        )
    )
    demux = builder.AddSystem(Demultiplexer(len(names), 1))
    builder.Connect(linear.get_output_port(), demux.get_input_port())
    for index, name in enumerate(names):
        builder.Connect(demux.get_output_port(index), visualizer.GetInputPort(name))
    stage = builder.AddSystem(
        TrajectorySource(PiecewisePolynomial.ZeroOrderHold(KNOT_TIMES_S, [STAGE_KNOTS]))
    )
    builder.Connect(stage.get_output_port(), visualizer.GetInputPort("stage"))
    return builder.Build(), visualizer


# ---------------------------------------------------------------------------
# Without a browser: a fake Meshcat records the calls.
# ---------------------------------------------------------------------------


class FakeMeshcat:
    """Records SetObject/SetTransform/SetProperty calls; answers HasPath."""

    def __init__(self):
        self.objects = {}
        self.properties = {}  # (path, property) -> list of (value, time)

    def SetObject(self, path, shape, rgba):
        self.objects[path] = (shape, rgba)

    def SetTransform(self, path, transform, time_in_recording=None):
        pass

    def SetProperty(self, path, prop, value, time_in_recording=None):
        self.properties.setdefault((path, prop), []).append((value, time_in_recording))

    def HasPath(self, path):
        return path in self.objects

    def last(self, path, prop):
        return self.properties[(path, prop)][-1]


def _publish_constant(inputs: dict[str, float], time_s: float = 0.25):
    """Force-publishes a BubbleVisualizer with constant inputs into a FakeMeshcat."""
    meshcat = FakeMeshcat()
    builder = DiagramBuilder()
    visualizer = builder.AddSystem(BubbleVisualizer(meshcat, TEST_PARAMS))
    for name, value in inputs.items():
        source = builder.AddSystem(ConstantVectorSource([value]))
        builder.Connect(source.get_output_port(), visualizer.GetInputPort(name))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    context.SetTime(time_s)
    diagram.ForcedPublish(context)
    return meshcat, visualizer


def _sent_values(meshcat: FakeMeshcat):
    for (path, prop), calls in meshcat.properties.items():
        for value, time_s in calls:
            yield path, prop, value, time_s


def test_publish_sends_spans_stage_and_recording_time():
    meshcat, visualizer = _publish_constant(
        {
            "robot_position_m": 0.4,
            "obstacle_position_m": 1.5,
            "braking_distance_m": 0.3,
            "obstacle_bubble_m": 0.2,
            "stage": 2.0,
            "tank_energy_J": 6.25,
            "total_energy_J": 20.0,
            "interaction_force_N": -10.0,
        },
        time_s=0.25,
    )
    robot = visualizer.path(ROBOT_BUBBLE)
    obstacle = visualizer.path(OBSTACLE_BUBBLE)
    # Spans [x_R, x_R + d_R] = [0.4, 0.7] and [x_O - d_O, x_O] = [1.3, 1.5]:
    # the node sits at the span centre and is scaled by the span length.
    np.testing.assert_allclose(meshcat.last(robot, "position")[0], [0.55, 0.0, 0.0])
    np.testing.assert_allclose(meshcat.last(robot, "scale")[0], [0.3, 1.0, 1.0])
    np.testing.assert_allclose(meshcat.last(obstacle, "position")[0], [1.4, 0.0, 0.0])
    np.testing.assert_allclose(meshcat.last(obstacle, "scale")[0], [0.2, 1.0, 1.0])
    for bubble in (robot, obstacle):
        shown = [
            index
            for index in STAGE_COLORS_RGB
            if meshcat.last(f"{bubble}/{stage_child_name(index)}", "visible")[0]
        ]
        assert shown == [2]
    # Bars: E_tot / E_ref = 2 is the clip ratio; H / H_ref = 0.5.
    bar_height_m = TEST_PARAMS.bar_height_m
    np.testing.assert_allclose(
        meshcat.last(visualizer.path("energy_bar"), "scale")[0], [1, 1, 2 * bar_height_m]
    )
    np.testing.assert_allclose(
        meshcat.last(visualizer.path("tank_bar"), "scale")[0], [1, 1, 0.5 * bar_height_m]
    )
    arrow = visualizer.path("force_arrow")
    assert meshcat.last(arrow, "visible")[0] is True
    np.testing.assert_allclose(
        meshcat.last(f"{arrow}/shaft", "scale")[0],
        [1, 1, 10.0 * TEST_PARAMS.force_scale_m_per_N],
    )
    # A negative force points the arrow's +z axis along world -x.
    qx, qy, qz, qw = meshcat.last(arrow, "quaternion")[0]  # three.js order
    arrow_axis_W = Quaternion(w=qw, x=qx, y=qy, z=qz).rotation() @ [0.0, 0.0, 1.0]
    np.testing.assert_allclose(arrow_axis_W, [-1.0, 0.0, 0.0], atol=1e-12)
    # Every drawing call is stamped with the Context time, so it enters a
    # recording; only the static bar feet are set once, unstamped.
    unstamped = {(path, prop) for path, prop, _, t in _sent_values(meshcat) if t is None}
    assert unstamped == {
        (visualizer.path("energy_bar"), "position"),
        (visualizer.path("tank_bar"), "position"),
    }
    stamped = {t for _, _, _, t in _sent_values(meshcat) if t is not None}
    assert stamped == {0.25}
    # The forced publish created the geometry it drew (none existed before).
    for bubble in (robot, obstacle):
        for index in STAGE_COLORS_RGB:
            assert f"{bubble}/{stage_child_name(index)}" in meshcat.objects
    assert f"{arrow}/shaft/body" in meshcat.objects
    # The documented path list names only nodes that exist (objects and their
    # ancestors), so existence checks built from it are meaningful.
    nodes = {
        "/".join(path.split("/")[:depth])
        for path in meshcat.objects
        for depth in range(2, path.count("/") + 2)
    }
    assert set(visualizer.scene_paths()) <= nodes


def test_nan_and_missing_inputs_hide_elements_and_send_no_nan():
    meshcat, visualizer = _publish_constant(
        {
            "robot_position_m": math.nan,
            "obstacle_position_m": 1.0,
            "braking_distance_m": math.inf,
            "obstacle_bubble_m": math.nan,
            "stage": math.nan,
            "total_energy_J": math.nan,
            "interaction_force_N": 5.0,
        }
    )
    for path, prop, value, _ in _sent_values(meshcat):
        values = value if isinstance(value, list) else [value]
        assert all(math.isfinite(float(v)) for v in values), (path, prop, value)
    assert meshcat.last(visualizer.path(ROBOT_BUBBLE), "visible")[0] is False
    assert meshcat.last(visualizer.path("force_arrow"), "visible")[0] is False
    assert meshcat.last(visualizer.path("energy_bar"), "visible")[0] is False
    # tank_energy_J is unconnected: hidden as well.
    assert meshcat.last(visualizer.path("tank_bar"), "visible")[0] is False
    obstacle = visualizer.path(OBSTACLE_BUBBLE)
    assert meshcat.last(obstacle, "visible")[0] is True
    # NaN d_O is drawn at (nearly) zero length; NaN stage means "no stages".
    assert meshcat.last(obstacle, "scale")[0][0] < 1e-3
    assert meshcat.last(f"{obstacle}/{stage_child_name(0)}", "visible")[0] is True


def test_unconnected_visualizer_publishes_without_error():
    meshcat, visualizer = _publish_constant({})
    assert meshcat.last(visualizer.path(ROBOT_BUBBLE), "visible")[0] is False
    assert meshcat.last(visualizer.path(OBSTACLE_BUBBLE), "visible")[0] is False


@pytest.mark.parametrize(
    "stage_value, expected", [(1.0, 1), (2.0, 2), (3.0, 3), (0.0, 0), (2.9999, 3), (7.0, 0)]
)
def test_stage_index_from_input(stage_value, expected):
    assert stage_index_from_input(stage_value) == expected


@pytest.mark.parametrize(
    "field, value",
    [
        ("publish_period_s", 0.0),
        ("bubble_alpha", 0.0),
        ("bubble_shape", "sphere"),
        ("energy_reference_J", -1.0),
        ("max_bar_ratio", 0.5),
        ("prefix", "msea"),
        ("indicator_origin_m", (0.0, 1.0)),
        ("axis_y_m", math.nan),
        ("bar_axis", "y"),
        ("legend_origin_m", (0.0, 1.0)),
        ("legend_origin_m", (0.0, math.inf, 1.0)),
        ("legend_row_height_m", 0.0),
    ],
)
def test_bad_params_raise_naming_the_parameter(field, value):
    with pytest.raises(ValueError, match=re.escape(field)):
        BubbleVisualizerParams(**{field: value})


def test_horizontal_bars_labels_and_legend():
    """bar_axis="x" bars grow along x; the legend and labels are created and listed."""
    params = dataclasses.replace(
        TEST_PARAMS,
        bar_axis="x",
        energy_label="$E_{tot}$",
        tank_label="tank $H$",
        legend_origin_m=(-3.0, 0.0, 1.6),
        energy_reference_J=10.0,
        force_scale_m_per_N=0.08,
    )
    meshcat = FakeMeshcat()
    builder = DiagramBuilder()
    visualizer = builder.AddSystem(BubbleVisualizer(meshcat, params))
    source = builder.AddSystem(ConstantVectorSource([5.0]))
    builder.Connect(source.get_output_port(), visualizer.GetInputPort("total_energy_J"))
    diagram = builder.Build()
    diagram.ForcedPublish(diagram.CreateDefaultContext())
    # E_tot / E_ref = 0.5: half the bar length, along x.
    np.testing.assert_allclose(
        meshcat.last(visualizer.path("energy_bar"), "scale")[0],
        [0.5 * params.bar_height_m, 1.0, 1.0],
    )
    for name in ("legend", "energy_label", "tank_label"):
        assert visualizer.path(name) in meshcat.objects, name
        assert visualizer.path(name) in visualizer.scene_paths()
    # The legend states the references and the arrow scale it draws with.
    text = " ".join(entry[2] for row in visualizer.legend_rows() for entry in row)
    assert "10 J" in text and "12.5 N" in text
    # Without a legend or labels, none of them is created or listed.
    assert not {"/msea/legend", "/msea/energy_label"} & set(
        BubbleVisualizer(FakeMeshcat(), TEST_PARAMS).scene_paths()
    )


def test_text_plane_is_a_self_contained_gltf():
    from msea_drake.systems import meshcat_text

    png = meshcat_text.label_png("$E_{tot}$", 1.5, 0.3)
    assert meshcat_text.png_size_px(png) == (300, 60)  # PIXELS_PER_M = 200
    gltf = json.loads(meshcat_text.textured_rectangle_gltf(png, 1.5, 0.3))
    assert gltf["images"][0]["uri"].startswith("data:image/png;base64,")
    assert gltf["buffers"][0]["uri"].startswith("data:application/octet-stream;base64,")
    assert gltf["accessors"][0]["max"] == [1.5, 0.3, 0.0]
    _, height_m = meshcat_text.image_plane(png, 3.0)
    assert height_m == pytest.approx(0.6)  # keeps the image's aspect ratio


# ---------------------------------------------------------------------------
# In a real browser.
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def recorded_run(tmp_path_factory):
    """Simulates the 1 s scenario while recording; returns (meshcat, visualizer, html)."""
    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    diagram, visualizer = build_diagram(meshcat)
    simulator = Simulator(diagram)
    meshcat.StartRecording(frames_per_second=1.0 / TEST_PARAMS.publish_period_s)
    simulator.Initialize()
    simulator.AdvanceTo(RUN_LENGTH_S)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    html_path = tmp_path_factory.mktemp("replay") / "bubbles.html"
    html_path.write_text(meshcat.StaticHtml())
    # The Meshcat (and its server) must outlive the live-page checks.
    return meshcat, visualizer, html_path


@pytest.fixture(scope="module")
def page():
    with browser.launch() as launched_page:
        yield launched_page


def _open(page, recorded_run, where):
    meshcat, visualizer, html_path = recorded_run
    browser.open_meshcat(page, meshcat.web_url() if where == "live" else html_path)
    browser.wait_for_paths(page, visualizer.scene_paths())
    browser.wait_for_animation(page)
    return visualizer


@pytest.mark.browser
@pytest.mark.parametrize("where", ["live", "file"])
def test_bubble_paths_exist_and_stage_colours_animate(page, recorded_run, where):
    visualizer = _open(page, recorded_run, where)
    assert browser.replay_duration_s(page) == pytest.approx(RUN_LENGTH_S, abs=1.0 / 64)
    robot = visualizer.path(ROBOT_BUBBLE)
    obstacle = visualizer.path(OBSTACLE_BUBBLE)
    colours = {}
    for time_s, stage in ((STAGE_I_TIME_S, 1), (STAGE_II_TIME_S, 2), (STAGE_III_TIME_S, 3)):
        browser.seek_replay(page, time_s)
        colours[stage] = browser.visible_colors(page, robot)
        assert _is_only_stage_colour(colours[stage], stage), (time_s, colours[stage])
        assert _is_only_stage_colour(browser.visible_colors(page, obstacle), stage)
        # The robot bubble node sits at the span centre, scaled by d_R. The
        # inputs are linear between knots and the replay interpolates linearly
        # between 1/64 s frames, so the only error is three.js float32 storage.
        x_R = _linear_input("robot_position_m", time_s)
        d_R = _linear_input("braking_distance_m", time_s)
        state = browser.object_color_and_visibility(page, robot)
        assert state["position_three"][0] == pytest.approx(x_R + 0.5 * d_R, abs=1e-5)
        assert state["scale"][0] == pytest.approx(d_R, abs=1e-5)
    assert colours[1] != colours[3]
    # F_I = 0 in Stage I: no arrow; F_I = -54 N at 0.9 s: arrow shown.
    arrow = visualizer.path("force_arrow")
    browser.seek_replay(page, STAGE_I_TIME_S)
    assert not browser.object_color_and_visibility(page, arrow)["effective_visible"]
    browser.seek_replay(page, STAGE_III_TIME_S)
    assert browser.object_color_and_visibility(page, arrow)["effective_visible"]
    assert browser.page_errors(page) == []


@pytest.mark.browser
def test_screenshot_shows_stage_colour(page, recorded_run, tmp_path):
    _open(page, recorded_run, "file")
    browser.seek_replay(page, STAGE_I_TIME_S)
    stage_one = browser.screenshot(page, tmp_path / "stage_one.png")
    browser.seek_replay(page, STAGE_III_TIME_S)
    stage_three = browser.screenshot(page, tmp_path / "stage_three.png")
    # A pixel "is green" when G exceeds R and B by 40/255. The translucent
    # (alpha 0.35) bubble over the grey-blue background measures about
    # (98, 167, 100) on average (G leads by ~65); the background and every
    # other object (purple/cyan bars, black arrow, red/yellow bubbles) never
    # has a green lead, as the Stage III frame checks.
    assert browser.count_pixels_dominated_by(stage_one, "g", margin=40) > 200
    assert browser.count_pixels_dominated_by(stage_three, "g", margin=40) == 0
    assert browser.count_pixels_dominated_by(stage_three, "r", margin=40) > 200
    # Near-colour check against the alpha blend of the Stage I green over a
    # mid-grey background (113, 113, 118), measured beside the bubble. Phong
    # shading spreads the rendered colour (median distance 33 from the blend),
    # so a tolerance of 30 keeps ~40 % of the ~1300 bubble pixels while
    # excluding every neutral grey of the background (the nearest grey is
    # ~46 away) and the Stage III red blend (~95 away).
    alpha = TEST_PARAMS.bubble_alpha
    blend = alpha * _rgb255(1) + (1 - alpha) * np.array([113, 113, 118])
    assert browser.count_pixels_near(stage_one, blend, tolerance=30) > 100
    assert browser.count_pixels_near(stage_three, blend, tolerance=30) == 0


@pytest.mark.browser
def test_empty_meshcat_page_fails_the_existence_check(page, recorded_run):
    _, visualizer, _ = recorded_run
    empty = Meshcat(MeshcatParams(host="localhost", port=0))
    browser.open_meshcat(page, empty.web_url())
    with pytest.raises(browser.MissingScenePathsError) as raised:
        browser.wait_for_paths(page, visualizer.scene_paths(), timeout_s=1.0)
    assert set(raised.value.missing) == set(visualizer.scene_paths())
    assert browser.missing_paths(page, [visualizer.path(ROBOT_BUBBLE)]) == [
        visualizer.path(ROBOT_BUBBLE)
    ]
    # The check did not create the nodes it looked for (no scene_tree.find()).
    assert not any(path.startswith("/msea") for path in browser.scene_paths(page))
    with pytest.raises(RuntimeError, match="no recording"):
        browser.seek_replay(page, 0.5)


def _publish_witness(inputs: dict, num_obstacles: int = 1):
    """Force-publishes a BubbleVisualizer fed with vector inputs (witness mode)."""
    meshcat = FakeMeshcat()
    builder = DiagramBuilder()
    visualizer = builder.AddSystem(
        BubbleVisualizer(meshcat, TEST_PARAMS, num_obstacles=num_obstacles)
    )
    for name, value in inputs.items():
        source = builder.AddSystem(ConstantVectorSource(np.atleast_1d(value)))
        builder.Connect(source.get_output_port(), visualizer.GetInputPort(name))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    context.SetTime(0.5)
    diagram.ForcedPublish(context)
    return meshcat, visualizer


def _local_axis_in_world(quaternion_xyzw, axis) -> np.ndarray:
    qx, qy, qz, qw = quaternion_xyzw
    return Quaternion(w=qw, x=qx, y=qy, z=qz).rotation() @ np.array(axis, dtype=float)


def test_bubbles_lie_along_the_contact_normal_of_the_critical_obstacle():
    """Witness mode: spans start at the witness points and follow u (any direction)."""
    u = np.array([1.0, 2.0, 2.0]) / 3.0
    robot_W = np.array([0.2, -0.1, 0.5])
    obstacle_W = robot_W + 1.5 * u
    far_robot_W, far_obstacle_W = np.zeros(3), np.array([5.0, 0.0, 0.0])
    meshcat, visualizer = _publish_witness(
        {
            # Row 1 is the critical obstacle; row 0 must not be drawn.
            "robot_witness_W": np.concatenate([far_robot_W, robot_W]),
            "obstacle_witness_W": np.concatenate([far_obstacle_W, obstacle_W]),
            "contact_normal_W": np.concatenate([[1.0, 0.0, 0.0], u]),
            "critical_obstacle": 1.0,
            "braking_distance_m": 0.3,
            "obstacle_bubble_m": 0.2,
            "interaction_force_N": -10.0,
            # The scalar positions are ignored when the witness points are given.
            "robot_position_m": 9.0,
            "obstacle_position_m": 9.0,
        },
        num_obstacles=2,
    )
    robot, obstacle = visualizer.path(ROBOT_BUBBLE), visualizer.path(OBSTACLE_BUBBLE)
    np.testing.assert_allclose(meshcat.last(robot, "position")[0], robot_W + 0.15 * u)
    np.testing.assert_allclose(meshcat.last(obstacle, "position")[0], obstacle_W - 0.1 * u)
    np.testing.assert_allclose(meshcat.last(robot, "scale")[0], [0.3, 1.0, 1.0])
    np.testing.assert_allclose(meshcat.last(obstacle, "scale")[0], [0.2, 1.0, 1.0])
    for bubble in (robot, obstacle):
        # The shape's length (local x) lies along u.
        along = _local_axis_in_world(meshcat.last(bubble, "quaternion")[0], [1, 0, 0])
        np.testing.assert_allclose(along, u, atol=1e-12)
    # F_I < 0 along u: the obstacle pushes the robot back, the arrow points along -u.
    arrow = visualizer.path("force_arrow")
    np.testing.assert_allclose(
        meshcat.last(arrow, "position")[0],
        robot_W + np.array([0.0, 0.0, TEST_PARAMS.arrow_height_m]),
    )
    pointing = _local_axis_in_world(meshcat.last(arrow, "quaternion")[0], [0, 0, 1])
    np.testing.assert_allclose(pointing, -u, atol=1e-12)


def test_witness_mode_falls_back_on_a_bad_normal_and_hides_on_nan_points():
    robot_W, obstacle_W = np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, -2.0])
    meshcat, visualizer = _publish_witness(
        {
            "robot_witness_W": robot_W,
            "obstacle_witness_W": obstacle_W,
            "contact_normal_W": [math.nan, 0.0, 0.0],
            "braking_distance_m": 0.5,
        }
    )
    robot = visualizer.path(ROBOT_BUBBLE)
    # u falls back to the direction between the witness points (-z here,
    # opposite to a shape axis: the half-turn case of the rotation).
    np.testing.assert_allclose(meshcat.last(robot, "position")[0], [0.0, 0.0, -0.25])
    along = _local_axis_in_world(meshcat.last(robot, "quaternion")[0], [1, 0, 0])
    np.testing.assert_allclose(along, [0.0, 0.0, -1.0], atol=1e-12)
    meshcat, visualizer = _publish_witness(
        {
            "robot_witness_W": [math.nan, 0.0, 0.0],
            "obstacle_witness_W": obstacle_W,
            "contact_normal_W": [1.0, 0.0, 0.0],
        }
    )
    assert meshcat.last(visualizer.path(ROBOT_BUBBLE), "visible")[0] is False
    assert meshcat.last(visualizer.path(OBSTACLE_BUBBLE), "visible")[0] is True
    for path, prop, value, _ in _sent_values(meshcat):
        values = value if isinstance(value, list) else [value]
        assert all(math.isfinite(float(v)) for v in values), (path, prop, value)


@pytest.mark.parametrize(
    "direction", [(1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.3, -0.4, 0.5)]
)
@pytest.mark.parametrize("axis", [(1.0, 0.0, 0.0), (0.0, 0.0, 1.0)])
def test_quaternion_from_axis_to(axis, direction):
    turned = _local_axis_in_world(quaternion_from_axis_to(axis, direction), axis)
    np.testing.assert_allclose(turned, np.array(direction) / np.linalg.norm(direction), atol=1e-12)
    assert quaternion_from_axis_to(axis, (0.0, 0.0, 0.0)) is None
    assert quaternion_from_axis_to(axis, (math.inf, 0.0, 0.0)) is None
