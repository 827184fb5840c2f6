"""The checks of an arm scenario before the run (msea_drake.scenes.arm.checks).

One test per check (docs/robot_checks.md), each with a broken scenario and
the one-line message it must give: the YAML key, the value, what is
expected and how to fix it, with no numpy reprs. Nothing is simulated.
"""

import dataclasses
import math

import numpy as np
import pytest
from test_robots import THIRD_PARTY_SCENARIOS, require_robot_data

from msea_drake.cli import EXIT_BAD_INPUT, main
from msea_drake.config import ScenarioError
from msea_drake.robots.model import LOCKED_JOINT_DEFAULT, joint_plan
from msea_drake.scenes.arm import checks
from msea_drake.scenes.arm.control_plant import make_arm_control_plant
from msea_drake.scenes.arm.scenario import load_arm_scenario, packaged_arm_scenarios

ROBOT_DATA = "package://example-robot-data/robots/"

# A three-joint arm with a two-finger gripper beyond its tool link: the
# fingers are prismatic, off the chain to the TCP ("tool"), and the right
# one mimics the left (a <mimic> tag). Primitive shapes only.
_GRIPPER_ARM = """<?xml version="1.0"?>
<robot name="gripper_arm">
  <link name="base"><inertial><mass value="2"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><cylinder radius="0.06" length="0.1"/></geometry></collision></link>
  {links}
  <link name="tool"><inertial><mass value="0.3"/>
    <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="tool_fix" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0 0 0.3"/></joint>
  {fingers}
</robot>
"""
_LINK = """
  <joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="l{i}"/>
    <origin xyz="0 0 {z}"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="60" velocity="2.0"/></joint>
  <link name="l{i}"><inertial><origin xyz="0 0 0.15"/><mass value="1.5"/>
    <inertia ixx="0.012" iyy="0.012" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.03" length="0.25"/>
    </geometry></collision></link>
"""
_FINGER = """
  <joint name="finger_{side}" type="prismatic"><parent link="tool"/>
    <child link="finger_{side}_link"/><axis xyz="0 {sign}1 0"/>
    <limit lower="0.01" upper="0.04" effort="20" velocity="0.2"/>{mimic}</joint>
  <link name="finger_{side}_link"><inertial><mass value="0.05"/>
    <inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial></link>
"""


def write_gripper_arm(folder) -> str:
    """The gripper arm's URDF in ``folder``; returns its path."""
    links = "".join(
        _LINK.format(i=i, parent="base" if i == 1 else f"l{i - 1}", z=0.05 if i == 1 else 0.3)
        for i in (1, 2, 3)
    )
    fingers = _FINGER.format(side="left", sign="", mimic="") + _FINGER.format(
        side="right", sign="-", mimic='<mimic joint="finger_left" multiplier="1" offset="0"/>'
    )
    path = folder / "gripper_arm.urdf"
    path.write_text(_GRIPPER_ARM.format(links=links, fingers=fingers))
    return str(path)


def gripper_arm_yaml(folder, robot_lines: str = "") -> str:
    """A scenario file of the gripper arm (``robot_lines`` added to its section)."""
    write_gripper_arm(folder)
    path = folder / "gripper.yaml"
    path.write_text(
        "extends: arm.yaml\n"
        "robot:\n"
        "  model: gripper_arm.urdf\n"
        "  tcp_frame: tool\n"
        "  home_position_rad: [0.4, 0.9, 0.9]\n" + robot_lines
    )
    return path


def refusal(action) -> ScenarioError:
    """The ScenarioError ``action()`` raises, checked to be one clean line."""
    with pytest.raises(ScenarioError) as caught:
        action()
    message = str(caught.value)
    assert "\n" not in message
    assert "np." not in message and "array(" not in message
    assert message == f"{caught.value.key}: {caught.value.value}: {caught.value.allowed}"
    return caught.value


def with_robot(scenario, **values):
    """The scenario with several ``robot`` keys changed at once (a new arm)."""
    return scenario.with_values({"robot": dataclasses.replace(scenario.robot, **values)})


@pytest.mark.parametrize("name", packaged_arm_scenarios())
def test_every_shipped_scenario_passes_every_check(name):
    if name in THIRD_PARTY_SCENARIOS:
        require_robot_data()
    scenario = load_arm_scenario(name)
    report = checks.check_arm_scenario(scenario)
    # Only the joints the file locks are off the arm's q (the z1's and the
    # SO-ARM100's grippers), at the value it gives.
    assert report["locked_joints_rad"] == dict(scenario.robot.locked_joints_rad or {})
    assert report["waypoints"] in (1, checks.WAYPOINT_COUNT)
    assert 0.0 < report["gravity_share"] <= checks.GRAVITY_SHARE
    assert report["stopping_distance_m"] <= scenario.estimator.perception_range_m


# --- joints ------------------------------------------------------------------


def test_joints_off_the_chain_are_locked_at_the_documented_default(tmp_path):
    scenario = load_arm_scenario(gripper_arm_yaml(tmp_path))
    config = scenario.robot
    control = make_arm_control_plant(config)
    assert control.info.joint_names == ("j1", "j2", "j3")
    plan = joint_plan(config)
    # 0 clipped to the fingers' limits [0.01, 0.04]; the mimic follows its leader.
    low = 0.01
    assert max(LOCKED_JOINT_DEFAULT, low) == low
    assert plan.locked_joints_rad == (("finger_left", low), ("finger_right", low))
    assert plan.defaulted == ("finger_left", "finger_right")
    # Welded where they were locked: 1 cm out along each finger's axis.
    context = control.plant.CreateDefaultContext()
    tool = control.plant.GetFrameByName("tool").CalcPoseInWorld(context)
    left = control.plant.GetFrameByName("finger_left_link").CalcPoseInWorld(context)
    right = control.plant.GetFrameByName("finger_right_link").CalcPoseInWorld(context)
    np.testing.assert_allclose(tool.inverse().multiply(left).translation(), [0, low, 0], atol=1e-12)
    np.testing.assert_allclose(
        tool.inverse().multiply(right).translation(), [0, -low, 0], atol=1e-12
    )


def test_a_locked_value_from_the_yaml_is_used(tmp_path):
    path = gripper_arm_yaml(
        tmp_path, "  locked_joints_rad: {finger_left: 0.03, finger_right: 0.02}\n"
    )
    plan = joint_plan(load_arm_scenario(path).robot)
    assert plan.locked_joints_rad == (("finger_left", 0.03), ("finger_right", 0.02))
    assert plan.defaulted == ()


def test_a_locked_joint_the_model_does_not_have_is_refused_by_name(tmp_path):
    path = gripper_arm_yaml(tmp_path, "  locked_joints_rad: {thumb: 0.0}\n")
    error = refusal(lambda: load_arm_scenario(path))
    assert error.key == "robot.locked_joints_rad.thumb"
    assert "its movable joints are j1, j2, j3, finger_left, finger_right" in error.allowed


def test_a_locked_value_outside_the_joints_limits_is_refused(tmp_path):
    path = gripper_arm_yaml(tmp_path, "  locked_joints_rad: {finger_left: 0.5}\n")
    error = refusal(lambda: load_arm_scenario(path))
    assert error.key == "robot.locked_joints_rad.finger_left"
    assert error.value == "0.5"
    assert "[0.01, 0.04]" in error.allowed


def test_a_mimic_joint_the_task_moves_is_refused_by_name(tmp_path):
    # The TCP on the right finger: the task moves it, its leader is locked.
    path = gripper_arm_yaml(tmp_path)
    text = path.read_text().replace(
        "home_position_rad: [0.4, 0.9, 0.9]", "home_position_rad: [0.4, 0.9, 0.9, 0.02]"
    )
    path.write_text(text.replace("tcp_frame: tool", "tcp_frame: finger_right_link"))
    error = refusal(lambda: load_arm_scenario(path))
    assert error.key == "robot.model"
    assert "'finger_right' mimics joint 'finger_left'" in error.allowed
    assert "robot.locked_joints_rad" in error.allowed


def test_a_home_that_counts_a_locked_joint_names_it(tmp_path):
    path = gripper_arm_yaml(tmp_path)
    path.write_text(path.read_text().replace("[0.4, 0.9, 0.9]", "[0.4, 0.9, 0.9, 0.02, 0.02]"))
    error = refusal(lambda: load_arm_scenario(path))
    assert error.key == "robot.home_position_rad"
    assert error.value == "[0.4, 0.9, 0.9, 0.02, 0.02]"
    assert "must have 3 values, one per joint of q (j1, j2, j3)" in error.allowed
    assert "finger_left = 0.01, finger_right = 0.01" in error.allowed


def test_the_z1s_gripper_is_locked_and_needs_no_home_value(tmp_path, capsys):
    """The issue's case: the z1's gripper joint had to be given in the home."""
    require_robot_data()
    scenario = with_robot(
        load_arm_scenario(),
        model=ROBOT_DATA + "z1_description/urdf/z1.urdf",
        tcp_frame="gripperStator",
        home_position_rad=(0.0, 1.5, -1.0, -0.5, 0.0, 0.0),
    )
    assert joint_plan(scenario.robot).locked_joints_rad == (("jointGripper", 0.0),)
    assert make_arm_control_plant(scenario.robot).info.num_joints == 6
    # Seven values (the gripper's too) name it, through the command line.
    file = tmp_path / "z1.yaml"
    file.write_text(
        "extends: arm.yaml\nrobot:\n"
        f"  model: {ROBOT_DATA}z1_description/urdf/z1.urdf\n"
        "  tcp_frame: gripperStator\n"
        "  home_position_rad: [0.0, 1.5, -1.0, -0.5, 0.0, 0.0, 0.0]\n"
    )
    assert main(["arm", "--scenario", str(file), "--out", str(tmp_path / "out")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("error: robot.home_position_rad: [0.0, 1.5, -1.0, -0.5, 0.0, 0.0, 0.0]")
    assert "jointGripper = 0.0" in line


# --- the home ----------------------------------------------------------------


def test_a_home_outside_the_limits_names_the_joint_and_its_limits():
    home = (0.0, -0.785, 0.0, 0.5, 0.0, 1.571, 0.785)  # panda_joint4 is in [-3.07, -0.07]
    error = refusal(lambda: load_arm_scenario().with_values({"robot.home_position_rad": home}))
    assert error.key == "robot.home_position_rad[3]"
    assert error.value == "0.5"
    assert "joint panda_joint4, [-3.0718, -0.0698]" in error.allowed


@pytest.mark.parametrize(
    ("home", "pair", "touches"),
    [
        ((0.0, 0.71, 0.0, -2.36, 0.0, 1.57, 0.79), "panda_link7 and the table", "the table"),
        ((0.0, 0.3, 0.0, -3.0, 0.0, 0.2, 0.78), "panda_link1 and panda_link7", "itself"),
    ],
)
def test_a_home_in_the_table_or_in_itself_is_refused(home, pair, touches):
    scenario = load_arm_scenario().with_values({"robot.home_position_rad": home})
    error = refusal(lambda: checks.check_collision_free(scenario))
    assert error.key == "robot.home_position_rad"
    assert error.value == checks._shown(home)
    assert f"at the home, {pair} overlap by" in error.allowed
    assert f"(the arm touches {touches})" in error.allowed


def test_a_start_in_the_table_is_refused():
    # p_ref(0) 3 cm below the table top: q(0) puts the hand into it.
    scenario = load_arm_scenario().with_values({"reference.center_m": (0.5, 0.0, -0.06)})
    postures = checks.check_waypoints(scenario)
    error = refusal(lambda: checks.check_collision_free(scenario, postures))
    assert error.key == "reference"
    assert error.value == "p_ref(0) = [0.5, -0.2, -0.03] m"
    assert "at q(0), the run's start, panda_hand and the table overlap by" in error.allowed


# --- reach -------------------------------------------------------------------


def test_an_unreachable_start_names_the_waypoint_and_the_fix():
    scenario = load_arm_scenario().with_values({"reference.center_m": (1.5, 0.0, 0.3)})
    error = refusal(lambda: checks.check_waypoints(scenario))
    assert error.key == "reference"
    assert error.value == "p_ref(0.000 s) = [1.5, -0.2, 0.33] m"
    assert "must be reachable by robot.tcp_frame 'panda_tcp'" in error.allowed
    assert "1.549 m from the base" in error.allowed
    assert "move reference.center_m toward the base" in error.allowed


def test_a_waypoint_out_of_reach_later_in_the_period_is_found():
    # x swings 0.5 m out: reachable at t = 0, not a quarter period later.
    scenario = load_arm_scenario().with_values(
        {
            "reference.amplitude_m": (0.5, 0.2, -0.03),
            "reference.angular_frequency_rad_per_s": (math.pi, math.pi, 2 * math.pi),
        }
    )
    assert checks.reference_times_s(scenario)[4] == pytest.approx(0.5)
    error = refusal(lambda: checks.check_waypoints(scenario))
    assert error.key == "reference"
    assert error.value.startswith("p_ref(0.250 s) = [0.8536, ")


# --- gravity -----------------------------------------------------------------


def test_torque_limits_that_cannot_hold_the_home_with_margin_are_refused():
    # Gravity needs 21.9 N m on panda_joint4 at the home: 25 N m holds it,
    # but only with 12 % to spare, less than the 20 % the check asks for.
    limits = (87.0, 87.0, 87.0, 25.0, 12.0, 12.0, 12.0)
    scenario = load_arm_scenario().with_values({"robot.torque_limits_N_m": limits})
    error = refusal(lambda: checks.check_gravity(scenario))
    assert error.key == "robot.torque_limits_N_m[3]"
    assert error.value == "25 N m"
    assert "must be at least 27.4 N m" in error.allowed
    assert "gravity needs 21.9 N m on joint panda_joint4 at the home" in error.allowed
    # The model's own 87 N m hold it: 25 % of the limit.
    share = checks.check_gravity(load_arm_scenario())
    assert share == pytest.approx(21.88 / 87.0, abs=1e-3)


# --- sensors -----------------------------------------------------------------


def test_a_missing_tcp_frame_lists_the_links():
    error = refusal(lambda: load_arm_scenario().with_values({"robot.tcp_frame": "flange"}))
    assert error.key == "robot.tcp_frame"
    assert error.value == "'flange'"
    assert "its links are panda_hand, panda_link0, panda_link1," in error.allowed
    assert "_parent" not in error.allowed  # Drake's joint frames are not offered


def test_a_perception_range_shorter_than_the_stopping_distance_is_refused():
    scenario = load_arm_scenario().with_values({"estimator.perception_range_m": 0.05})
    error = refusal(lambda: checks.check_perception_range(scenario))
    assert error.key == "estimator.perception_range_m"
    assert error.value == "0.05 m"
    # (0.656 + 0.157 m/s) x 5 x 10 ms + 0.656^2 / (2 x 10 m/s^2)
    assert "must be at least 0.062 m" in error.allowed
    assert checks.stopping_distance_m(scenario) == pytest.approx(
        (0.65598 + math.pi * 0.3 / 6.0) * 0.05 + 0.65598**2 / 20.0, rel=1e-4
    )


@pytest.mark.parametrize(
    ("values", "key", "expected"),
    [
        (
            {"sensor.camera.target_m": (1.5, 0.2, 0.29)},
            "sensor.camera.target_m",
            "p_ref(0.000 s) = [0.5, -0.2, 0.33] m is 46 deg off its axis",
        ),
        (
            {"sensor.camera.max_depth_m": 0.8},
            "sensor.camera.max_depth_m",
            "must reach the workspace: p_ref(0.000 s) = [0.5, -0.2, 0.33] m is 1.070 m deep",
        ),
    ],
)
def test_a_camera_that_cannot_see_the_workspace_is_refused(values, key, expected):
    scenario = load_arm_scenario("arm_depth_camera").with_values(values)
    error = refusal(lambda: checks.check_camera_view(scenario, checks.check_waypoints(scenario)))
    assert error.key == key
    assert expected in error.allowed


# --- errors ------------------------------------------------------------------


def test_the_command_exits_2_with_one_line_before_simulating(tmp_path, capsys):
    file = tmp_path / "broken.yaml"
    file.write_text("extends: arm.yaml\nreference:\n  center_m: [1.5, 0.0, 0.3]\n")
    out = tmp_path / "out"
    assert main(["arm", "--scenario", str(file), "--out", str(out)]) == EXIT_BAD_INPUT == 2
    captured = capsys.readouterr()
    (line,) = captured.err.strip().splitlines()
    assert line.startswith("error: reference: p_ref(0.000 s) = [1.5, -0.2, 0.33] m: must be ")
    assert "Traceback" not in captured.err + captured.out
    assert not (out / "summary.json").exists()  # nothing was run


def test_the_z1s_unreachable_start_is_one_clean_line(tmp_path, capsys):
    """The issue's case: exit 1 with numpy array reprs in the message."""
    require_robot_data()
    file = tmp_path / "z1.yaml"
    file.write_text(
        "extends: arm.yaml\nrobot:\n"
        f"  model: {ROBOT_DATA}z1_description/urdf/z1.urdf\n"
        "  tcp_frame: gripperStator\n"
        "  home_position_rad: [0.0, 1.5, -1.0, -0.5, 0.0, 0.0]\n"
    )
    assert main(["arm", "--scenario", str(file), "--out", str(tmp_path / "out")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("error: reference: p_ref(0.000 s) = [0.5, -0.2, 0.33] m: ")
    assert "np.float64" not in line and "array(" not in line


def test_the_checked_loader_refuses_a_scenario_the_checks_refuse(tmp_path):
    file = tmp_path / "far.yaml"
    file.write_text("extends: arm.yaml\nestimator:\n  perception_range_m: 0.05\n")
    assert checks.load_checked_arm_scenario("arm").name == "arm"
    error = refusal(lambda: checks.load_checked_arm_scenario(file))
    assert error.key == "estimator.perception_range_m"


def test_the_campaign_and_the_hardware_commands_check_the_scenario(tmp_path):
    """Every entry point that loads one arm scenario checks it: the campaign's
    base (the scene table's loader) and robot-sim / control's."""
    from types import SimpleNamespace

    from msea_drake.hardware.cli import load_hardware_scenario
    from msea_drake.scenes.arm.campaign import SCENE

    file = tmp_path / "far.yaml"
    file.write_text("extends: arm.yaml\nestimator:\n  perception_range_m: 0.05\n")
    assert refusal(lambda: SCENE.load_scenario(file)).key == "estimator.perception_range_m"
    args = SimpleNamespace(scenario=str(file), seed=None, duration=None)
    assert refusal(lambda: load_hardware_scenario(args)).key == "estimator.perception_range_m"
    args.scenario = None
    assert load_hardware_scenario(args).name == "arm"
