"""The controller table (msea_drake/controllers/registry.py, docs/controllers.md).

Every list of controllers derives from ``CONTROLLERS``; a new controller is
its core file plus one ``ControllerSpec``. The dummy controller below is built
from a spec only (its factory reads the StackConfig) and runs on both scenes
through the scenes' ordinary builders.
"""

import numpy as np
import pytest

from msea_drake.controllers import registry
from msea_drake.controllers.registry import (
    CONTROLLER_NAMES,
    CONTROLLERS,
    IC,
    MSEA,
    PFL,
    SEA,
    SSM,
    ControllerSpec,
    PlotStyle,
    controller_spec,
    registered,
)
from msea_drake.core.controllers import ImpedanceController


def test_the_table_is_the_one_list_of_controllers():
    from msea_drake import cli, report
    from msea_drake.campaign.summary import tab_colors
    from msea_drake.scenes.arm import job as arm_job
    from msea_drake.scenes.arm.scenario import ARM_CONTROLLER_NAMES, ARM_DEFAULT_CONTROLLERS
    from msea_drake.scenes.registry import KNOWN_CONTROLLERS, scene_spec
    from msea_drake.scenes.slider.scenario import CONTROLLER_NAMES as SLIDER_NAMES
    from msea_drake.stack_config import CONTROLLER_FACTORIES

    assert CONTROLLER_NAMES == (IC, SEA, SSM, PFL, MSEA) == ("IC", "SEA", "SSM", "PFL", "MSEA")
    assert tuple(spec.name for spec in CONTROLLERS) == CONTROLLER_NAMES
    assert ARM_CONTROLLER_NAMES == KNOWN_CONTROLLERS == tuple(CONTROLLER_FACTORIES)
    # The slider offers no body regions: PFL, which needs them, is not offered.
    assert SLIDER_NAMES == (IC, SEA, SSM, MSEA)
    assert "body_regions" in controller_spec(PFL).needs
    assert ARM_DEFAULT_CONTROLLERS == (IC, SEA, MSEA)
    # The command line's lists come from the scene rows (msea_drake.scenes.registry).
    parser = cli.build_parser()
    assert parser.parse_args(["paper"]).controllers == SLIDER_NAMES
    every = ",".join(ARM_CONTROLLER_NAMES)
    assert parser.parse_args(["arm", "--controllers", every]).controllers == ARM_CONTROLLER_NAMES
    assert parser.parse_args(["arm"]).controllers == ARM_DEFAULT_CONTROLLERS
    assert scene_spec("slider").get("controllers") == SLIDER_NAMES
    assert scene_spec("arm").get("controllers") == ARM_CONTROLLER_NAMES
    # One colour table: every figure reads the specs' styles.
    for spec in CONTROLLERS:
        assert report.CONTROLLER_COLORS[spec.name] == spec.style.color
        assert report.CONTROLLER_STYLES[spec.name] == spec.style.linestyle
        assert arm_job.COLORS[spec.name] == tab_colors()[spec.name] == spec.style.tab_color
        assert arm_job.STYLES[spec.name] == spec.style.linestyle
        assert spec.params_key in {"ic", "sea", "ssm", "pfl", "msea"}


def test_controller_names_are_spelt_only_in_the_table():
    """No Python string of the package but the table's is a controller's name:
    every other file takes the names from ``msea_drake.controllers.registry``."""
    import ast
    from pathlib import Path

    package = Path(registry.__file__).resolve().parents[1]
    spelt = set()
    for path in package.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and node.value in CONTROLLER_NAMES:
                spelt.add(path.relative_to(package).as_posix())
    assert spelt == {"controllers/registry.py"}


def test_the_styles_are_the_figures_colours():
    """The colours the figures had before the table (issue 26: unchanged)."""
    assert registry.colors() == {
        "IC": "#0072B2",
        "SEA": "#E69F00",
        "SSM": "#56B4E9",
        "PFL": "#D55E00",
        "MSEA": "#009E73",
    }
    assert registry.tab_colors() == {
        "IC": "tab:blue",
        "SEA": "tab:orange",
        "SSM": "tab:purple",
        "PFL": "tab:red",
        "MSEA": "tab:green",
    }
    assert registry.linestyles() == {"IC": "-", "SEA": "-", "SSM": "--", "PFL": "-.", "MSEA": "-"}


def test_a_spec_refuses_an_unknown_need_and_a_name_twice():
    with pytest.raises(ValueError, match="unknown scene offers"):
        ControllerSpec("X", "ic", lambda stack: None, ("teleportation",), PlotStyle("k", "k"))
    with pytest.raises(ValueError, match="already in the table"):
        with registered(controller_spec(IC)):
            pass
    with pytest.raises(ValueError, match="controller = 'NOPE' is not allowed"):
        controller_spec("NOPE")


class CountingController:
    """A dummy controller: IC's law, counting its ticks."""

    has_stages = False

    def __init__(self, robot, gains):
        self._inner = ImpedanceController(robot, gains)
        self.robot = robot
        self.ticks = 0

    def initial_state(self):
        return self._inner.initial_state()

    def step(self, state, inputs):
        self.ticks += 1
        return self._inner.step(state, inputs)


def dummy_spec(built):
    """A spec whose factory records each controller it builds in ``built``."""

    def factory(stack):
        controller = CountingController(stack.robot, stack.ic)
        built.append(controller)
        return controller

    return ControllerSpec(
        name="DUMMY",
        params_key="ic",
        factory=factory,
        needs=("axis",),
        style=PlotStyle("#000000", "tab:gray", ":"),
        default_on_arm=False,
        summary="IC's law, counting its ticks (test only)",
    )


def test_a_dummy_controller_from_a_spec_runs_on_the_slider():
    from msea_drake.scenes.slider.diagram import build_slider_diagram, simulate
    from msea_drake.scenes.slider.scenario import load_scenario

    scenario = load_scenario().with_values({"duration_s": 1.0})
    built = []
    with registered(dummy_spec(built)):
        assert "DUMMY" in [spec.name for spec in registry.controller_specs()]
        dummy_log = simulate(build_slider_diagram(scenario, "DUMMY"))
    assert "DUMMY" not in [spec.name for spec in registry.controller_specs()]
    with pytest.raises(ValueError, match="DUMMY"):
        build_slider_diagram(scenario, "DUMMY")
    assert len(built) == 1 and built[0].ticks > 0
    # IC's law behind another name: the same run, tick for tick.
    ic_log = simulate(build_slider_diagram(scenario, IC))
    np.testing.assert_array_equal(dummy_log.robot_position_m, ic_log.robot_position_m)
    np.testing.assert_array_equal(dummy_log.interaction_force_N, ic_log.interaction_force_N)


def test_a_dummy_controller_from_a_spec_runs_on_the_arm():
    from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    scenario = load_arm_scenario()
    built = []
    with registered(dummy_spec(built)):
        dummy_log = simulate_arm(build_arm_diagram(scenario, "DUMMY"), duration_s=0.3)
    assert len(built) == 1 and built[0].ticks > 0
    ic_log = simulate_arm(build_arm_diagram(scenario, IC), duration_s=0.3)
    assert dummy_log.time_s.size > 0
    np.testing.assert_array_equal(dummy_log.time_s, ic_log.time_s)
    np.testing.assert_array_equal(dummy_log.robot_position_rad, ic_log.robot_position_rad)
