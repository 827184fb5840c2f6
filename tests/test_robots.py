"""Robots as data: the ``robot`` section, model loading, base pose, errors."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import DiagramBuilder

from msea_drake.config import ScenarioError
from msea_drake.models import urdf_directory
from msea_drake.robots.model import (
    ROBOT_DATA_DISTRIBUTION,
    RobotModelConfig,
    package_paths,
    resolve_model_path,
)
from msea_drake.scenes.arm.diagram import scene_config
from msea_drake.scenes.arm.scenario import load_arm_scenario, packaged_arm_scenarios
from msea_drake.scenes.arm.world import (
    PANDA_HOME_POSITION_RAD,
    ArmSceneConfig,
    add_arm_scene,
    make_arm_control_plant,
)

REPOSITORY = Path(__file__).resolve().parents[1]

#: The shipped scenarios of example-robot-data's arms (their names live in data).
THIRD_PARTY_SCENARIOS = tuple(
    name
    for name in packaged_arm_scenarios()
    if "package://example-robot-data/" in (REPOSITORY / "msea_drake/scenarios" / name).read_text()
)


def require_robot_data():
    """Skips without the ``robots`` extra; under CI=true a missing extra fails."""
    if ROBOT_DATA_DISTRIBUTION in package_paths():
        return
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI=true: the optional {ROBOT_DATA_DISTRIBUTION!r} must be installed")
    pytest.skip(f"the optional {ROBOT_DATA_DISTRIBUTION!r} is not installed")


def tcp_pose(control, q) -> RigidTransform:
    context = control.plant.CreateDefaultContext()
    control.plant.SetPositions(context, np.asarray(q))
    return control.tcp_frame.CalcPoseInWorld(context)


def test_the_default_robot_is_our_panda():
    control = make_arm_control_plant()
    assert control.info.num_joints == 7
    assert control.info.base_frame_name == "panda_link0"
    assert control.tcp_frame.name() == "panda_tcp"
    np.testing.assert_array_equal(control.info.home_position_rad, PANDA_HOME_POSITION_RAD)
    # The model's own limits (urdf/panda.urdf) when the section sets none.
    assert control.torque_limits_N_m == (87.0,) * 4 + (12.0,) * 3


def test_moving_the_base_moves_the_control_plants_tcp_rigidly():
    """The controller's plant honours base_position_m and base_rpy_rad."""
    base = RigidTransform(RollPitchYaw(0.1, -0.2, 0.7), [0.3, -0.4, 0.25])
    moved = make_arm_control_plant(
        RobotModelConfig(
            base_position_m=tuple(base.translation()),
            base_rpy_rad=tuple(RollPitchYaw(base.rotation()).vector()),
        )
    )
    origin = make_arm_control_plant()
    q = np.array(PANDA_HOME_POSITION_RAD) + np.array([0.3, -0.2, 0.1, 0.2, -0.3, 0.1, 0.4])
    expected = base @ tcp_pose(origin, q)
    actual = tcp_pose(moved, q)
    np.testing.assert_allclose(actual.translation(), expected.translation(), atol=1e-12)
    np.testing.assert_allclose(actual.rotation().matrix(), expected.rotation().matrix(), atol=1e-12)


def test_scene_and_control_plant_agree_on_a_moved_base():
    """Both plants come from one section: the same TCP pose at the same q."""
    scenario = load_arm_scenario().with_values(
        {
            "robot.base_position_m": (0.05, -0.1, 0.02),
            "robot.base_rpy_rad": (0.0, 0.0, 0.2),
            "reference.center_m": (0.5, -0.05, 0.32),
        }
    )
    config = scene_config(scenario)
    builder = DiagramBuilder()
    scene = add_arm_scene(builder, config)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = scene.plant.GetMyContextFromRoot(context)
    control = make_arm_control_plant(scenario.robot)
    tcp_in_scene = scene.plant.GetFrameByName("panda_tcp", scene.robot_model).CalcPoseInWorld(
        plant_context
    )
    q0 = scene.plant.GetPositions(plant_context, scene.robot_model)
    np.testing.assert_allclose(
        tcp_in_scene.translation(), tcp_pose(control, q0).translation(), atol=1e-12
    )
    # q(0) puts the TCP on its reference at t = 0, with the base moved.
    np.testing.assert_allclose(
        tcp_in_scene.translation(), scenario.reference.position_m(0.0), atol=1e-6
    )
    # The table top is at the base's height.
    table = scene.plant.GetBodyByName("table")
    (geometry,) = scene.plant.GetCollisionGeometriesForBody(table)
    inspector = scene.scene_graph.model_inspector()
    top_z = inspector.GetPoseInFrame(geometry).translation()[2] + 0.5 * config.scene.table_size_m[2]
    assert top_z == pytest.approx(0.02, abs=1e-12)


@pytest.mark.parametrize(
    ("values", "key"),
    [
        ({"robot.model": "package://no_such_package/arm.urdf"}, "robot.model"),
        ({"robot.model": "/nonexistent/arm.urdf"}, "robot.model"),
        ({"robot.model": "arm.stl"}, "robot.model"),
        ({"robot.home_position_rad": (0.0, 0.0, 0.0)}, "robot.home_position_rad"),
        ({"robot.home_position_rad": (0.0,) * 7}, "robot.home_position_rad[3]"),
        ({"robot.tcp_frame": "no_such_frame"}, "robot.tcp_frame"),
        ({"robot.torque_limits_N_m": (100.0,) * 7}, "robot.torque_limits_N_m[0]"),
        ({"robot.torque_limits_N_m": (10.0,) * 6}, "robot.torque_limits_N_m"),
        ({"robot.velocity_limits_rad_per_s": (-1.0,) * 7}, "robot.velocity_limits_rad_per_s[0]"),
        ({"robot.collision": "voxels"}, "robot.collision"),
        ({"robot.base_rpy_rad": (0.0, float("nan"), 0.0)}, "robot.base_rpy_rad[1]"),
    ],
)
def test_a_bad_robot_section_names_the_key(values, key):
    with pytest.raises(ValueError, match=key.replace("[", r"\[").replace("]", r"\]")):
        load_arm_scenario().with_values(values)


def test_a_missing_extra_names_the_key_and_the_extra(monkeypatch):
    import msea_drake.robots.model as model

    monkeypatch.setattr(model, "package_paths", lambda: {"msea_drake": urdf_directory()})
    with pytest.raises(ValueError, match=r"robot\.model.*example-robot-data.*\[robots\]"):
        resolve_model_path("package://example-robot-data/robots/ur_description/urdf/x.urdf")


def test_the_cli_refuses_a_missing_model_with_one_error_line(tmp_path):
    scenario = tmp_path / "mine.yaml"
    scenario.write_text("extends: arm.yaml\nrobot:\n  model: my_arm.urdf\n")
    result = subprocess.run(
        [sys.executable, "-m", "msea_drake.cli", "arm", "--scenario", str(scenario)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("error: robot.model")
    assert str(tmp_path / "my_arm.urdf") in lines[0]


# A three-joint arm of the user's own, with an STL collision mesh (which Drake
# refuses as it is), no transmissions (so no actuators) and a world link.
_USER_ARM = """<?xml version="1.0"?>
<robot name="user_arm">
  <link name="world"/>
  <joint name="fix" type="fixed"><parent link="world"/><child link="base"/>
    <origin xyz="0 0 0.05"/></joint>
  <link name="base"><inertial><mass value="2"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><cylinder radius="0.06" length="0.1"/></geometry></collision></link>
  {links}
  <link name="tool"/>
  <joint name="tool_fix" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0 0 0.3"/></joint>
</robot>
"""
_USER_LINK = """
  <joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="l{i}"/>
    <origin xyz="0 0 {z}"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="{effort}" velocity="2.0"/>
    <dynamics damping="{damping}"/></joint>
  <link name="l{i}"><inertial><origin xyz="0 0 0.15"/><mass value="1.5"/>
    <inertia ixx="0.012" iyy="0.012" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><mesh filename="meshes/link.stl"/></geometry></collision></link>
"""


def write_user_arm(folder: Path) -> Path:
    import trimesh

    (folder / "meshes").mkdir(parents=True)
    link = trimesh.creation.cylinder(radius=0.035, height=0.3)
    link.apply_translation([0.0, 0.0, 0.15])
    link.export(folder / "meshes" / "link.stl")
    links = "".join(
        _USER_LINK.format(
            i=i,
            parent="base" if i == 1 else f"l{i - 1}",
            z=0.05 if i == 1 else 0.3,
            effort=60.0,
            damping=0.5 * i,
        )
        for i in (1, 2, 3)
    )
    path = folder / "user_arm.urdf"
    path.write_text(_USER_ARM.format(links=links))
    return path


@pytest.mark.parametrize("collision", ["convex_hull", "capsules"])
def test_a_users_own_urdf_loads_from_a_relative_path(tmp_path, collision, monkeypatch):
    monkeypatch.setenv("MSEA_DRAKE_CACHE", str(tmp_path / "cache"))
    write_user_arm(tmp_path / "my_robot")
    scenario_file = tmp_path / "mine.yaml"
    scenario_file.write_text(
        "extends: arm.yaml\n"
        "robot:\n"
        "  model: my_robot/user_arm.urdf\n"
        "  tcp_frame: tool\n"
        "  home_position_rad: [0.4, 0.9, 0.9]\n"
        f"  collision: {collision}\n"
    )
    scenario = load_arm_scenario(scenario_file)
    control = make_arm_control_plant(scenario.robot)
    info = control.info
    assert info.joint_names == ("j1", "j2", "j3")
    # The URDF's effort limits became the actuators' (no transmissions given).
    assert control.torque_limits_N_m == (60.0, 60.0, 60.0)
    np.testing.assert_allclose(info.joint_damping_N_m_s_per_rad, [0.5, 1.0, 1.5])
    # Its world joint's offset is kept under the (here zero) base pose.
    context = control.plant.CreateDefaultContext()
    base = control.plant.GetFrameByName("base").CalcPoseInWorld(context)
    np.testing.assert_allclose(base.translation(), [0.0, 0.0, 0.05], atol=1e-12)
    builder = DiagramBuilder()
    # (A 3-joint arm cannot hold a 6-D TCP pose: the scene at its home.)
    config = ArmSceneConfig(robot=scenario.robot)
    scene = add_arm_scene(builder, config)
    inspector = scene.scene_graph.model_inspector()
    shapes = {type(inspector.GetShape(g)).__name__ for g in scene.robot_geometry_ids}
    assert ("Convex" if collision == "convex_hull" else "Capsule") in shapes


def test_packaged_names_load_without_a_path():
    assert "arm.yaml" in packaged_arm_scenarios()
    assert load_arm_scenario("arm").robot == load_arm_scenario().robot


def test_extends_merges_sections_key_by_key(tmp_path):
    file = tmp_path / "faster.yaml"
    file.write_text("extends: arm.yaml\nreference:\n  center_m: [0.5, 0.0, 0.32]\n")
    base, derived = load_arm_scenario(), load_arm_scenario(file)
    assert derived.reference.center_m == (0.5, 0.0, 0.32)
    # Everything else of the section and of the file is the base's.
    assert derived.reference.amplitude_m == base.reference.amplitude_m
    assert derived.msea == base.msea and derived.scene == base.scene
    cycle = tmp_path / "cycle.yaml"
    cycle.write_text("extends: cycle.yaml\n")
    with pytest.raises(ScenarioError, match="extends"):
        load_arm_scenario(cycle)


@pytest.mark.parametrize("name", THIRD_PARTY_SCENARIOS)
def test_each_shipped_robot_loads_with_its_own_limits(name):
    require_robot_data()
    scenario = load_arm_scenario(name)
    control = make_arm_control_plant(scenario.robot)
    info = control.info
    assert info.num_joints == len(scenario.robot.home_position_rad)
    assert np.all(info.torque_limits_N_m > 0.0) and np.all(np.isfinite(info.torque_limits_N_m))
    # The reference is reachable: q(0) puts the TCP on it.
    config = scene_config(scenario)
    q0 = np.asarray(config.robot_initial_position_rad)
    np.testing.assert_allclose(
        tcp_pose(control, q0).translation(), scenario.reference.position_m(0.0), atol=1e-6
    )


def test_no_python_file_names_a_third_party_robot():
    """Robots are data: their names appear only in scenario files and docs."""
    names = ("ur5", "xarm", "kinova")
    offenders = [
        str(path.relative_to(REPOSITORY))
        for path in (REPOSITORY / "msea_drake").rglob("*.py")
        if any(name in path.read_text().lower() for name in names)
    ]
    assert offenders == []


def test_the_robot_extra_is_declared():
    import tomllib

    extras = tomllib.loads((REPOSITORY / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]
    # The models' package, whatever else the extra brings (mesh tools).
    assert "example-robot-data" in extras["robots"]
    assert len(THIRD_PARTY_SCENARIOS) >= 2


def test_describe_arm_prints_yaml_that_loads_back(capsys):
    """``msea-drake describe arm`` output is a scenario file (vectors as YAML lists)."""
    from msea_drake.cli import main
    from msea_drake.scenes.arm.scenario import arm_scenario_from_yaml

    assert main(["describe", "arm"]) == 0
    assert arm_scenario_from_yaml(capsys.readouterr().out) == load_arm_scenario()
