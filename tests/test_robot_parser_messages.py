"""Drake's parser warnings name the user's model file (issue 27, section 5).

Drake parses a rewritten copy of the model (``<literal-string>.urdf`` for a
URDF with a world link, or a file in the cache); its messages are said again
naming the model file and the element (msea_drake.robots.parser_messages).
Expected, harmless ones (joint friction, gear ratios, ROS-only tags) are one
plain sentence per model, and every sentence is said once per process.
"""

import logging
import threading

import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder
from test_robots import require_robot_data

from msea_drake.robots import parser_messages
from msea_drake.robots.model import RobotModelConfig, add_robot_model
from msea_drake.robots.parser_messages import ParserMessages, enclosing_element

INERTIAL = (
    '<inertial><mass value="1"/>'
    '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
)
#: Principal moments 1, 1, 3 break the triangle inequality: a warning that
#: is not one of the expected kinds.
BAD_INERTIAL = (
    '<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="3" ixy="0" ixz="0" iyz="0"/>'
    "</inertial>"
)
# The world link makes the loader parse a rewritten string (the unwelded URDF).
ARM = f"""<?xml version="1.0"?>
<robot name="warned_arm">
  <link name="world"/>
  <joint name="world_fix" type="fixed"><parent link="world"/><child link="base"/></joint>
  <link name="base">{INERTIAL}</link>
  <link name="l1">{BAD_INERTIAL}</link>
  <link name="tool">{INERTIAL}</link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit effort="10" velocity="1" lower="-1" upper="1"/>
    <dynamics damping="0.1" friction="0.5"/>
    <safety_controller k_velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="tool"/><axis xyz="0 1 0"/>
    <limit effort="10" velocity="1" lower="-1" upper="1"/>
    <dynamics damping="0.1" friction="0.3"/>
  </joint>
  {{extra}}
</robot>
"""


@pytest.fixture(autouse=True)
def nothing_said_yet(monkeypatch):
    """Each test starts in a process that has said nothing."""
    monkeypatch.setattr(parser_messages, "_SAID", set())


def _load(path):
    config = RobotModelConfig(model=str(path), tcp_frame="tool", home_position_rad=(0.0, 0.0))
    add_robot_model(MultibodyPlant(0.0), config)


def _said(caplog) -> list[str]:
    return [record.getMessage() for record in caplog.records]


def test_the_warnings_name_the_model_file_and_are_said_once(tmp_path, caplog):
    path = tmp_path / "warned_arm.urdf"
    path.write_text(ARM.format(extra=""))
    caplog.set_level(logging.WARNING)
    _load(path)
    said = _said(caplog)
    named = f"robot.model {str(path)!r}"
    # Nothing names the parsed copy, and Drake's own records are not logged.
    assert not any("<literal-string>" in message for message in said), said
    assert not any(record.name == "drake" for record in caplog.records)
    # The expected ones: one plain sentence per kind, naming every element.
    friction = [message for message in said if "friction" in message]
    assert friction == [
        f"{named}: Drake does not model joint friction: the <dynamics friction> of joints "
        "j1, j2 is left out (their <dynamics damping> is simulated)"
    ]
    (tag,) = [message for message in said if "safety_controller" in message]
    assert tag.startswith(f"{named}: Drake does not read <safety_controller>")
    assert "those of joint 'j1' are ignored" in tag
    # Another warning: Drake's text, with the model and the element.
    (inertia,) = [message for message in said if "inertia" in message]
    assert inertia.startswith(f"{named} (link 'l1'): While parsing inertia matrix")
    assert len(said) == 3
    # Parsed again (the controller's plant, the checks): nothing new is said.
    _load(path)
    assert len(_said(caplog)) == 3


def _transmission(name: str, joint: str, reduction: float) -> str:
    """A ROS SimpleTransmission on ``joint``, one line (Drake's messages give a line)."""
    return (
        f'<transmission name="{name}"><type>transmission_interface/SimpleTransmission'
        f'</type><joint name="{joint}"><hardwareInterface>x</hardwareInterface></joint>'
        f'<actuator name="{name}_motor"><mechanicalReduction>{reduction}</mechanicalReduction>'
        "</actuator></transmission>\n"
    )


def test_the_xarm7s_gear_ratios_are_said_once_with_their_transmissions(tmp_path, caplog):
    path = tmp_path / "geared.urdf"
    transmissions = "".join(_transmission(f"tran{index}", f"j{index}", 100) for index in (1, 2))
    path.write_text(ARM.format(extra=transmissions))
    caplog.set_level(logging.WARNING)
    _load(path)
    (geared,) = [message for message in _said(caplog) if "mechanicalReduction" in message]
    assert f"{str(path)!r}" in geared
    assert "the <mechanicalReduction> of transmissions tran1, tran2 is ignored" in geared


def test_transmissions_on_fixed_joints_are_one_sentence(tmp_path, caplog):
    """The Kinova's fingers: Drake skips a transmission per fixed finger joint."""
    path = tmp_path / "fingers.urdf"
    fingers = "".join(
        f'<link name="finger{index}">{INERTIAL}</link>'
        f'<joint name="finger{index}_joint" type="fixed"><parent link="tool"/>'
        f'<child link="finger{index}"/></joint>\n'
        + _transmission(f"finger{index}_trans", f"finger{index}_joint", 1)
        for index in (1, 2, 3)
    )
    path.write_text(ARM.format(extra=fingers))
    caplog.set_level(logging.WARNING)
    _load(path)
    said = _said(caplog)
    (skipped,) = [message for message in said if "fixed joint" in message]
    assert f"{str(path)!r}" in skipped
    assert "finger1_trans, finger2_trans, finger3_trans are left out" in skipped
    assert not any("Skipping transmission" in message for message in said)


def test_an_error_names_the_model_file_and_the_element(tmp_path):
    """A joint of a type Drake does not know: Drake refuses the model, and the
    message names the user's file and the element, not Drake's copy.

    (A material given two colours, the Kinova's case, was the example here;
    the loader now renames the second definition: tests/test_robot_materials.py.)
    """
    path = tmp_path / "bad_joint.urdf"
    links = (  # one line each: Drake's messages give a line
        f'<link name="green">{INERTIAL}<visual><geometry><box size="1 1 1"/></geometry>'
        "</visual></link>"
        '<joint name="green_fix" type="wobbly"><parent link="tool"/>'
        '<child link="green"/></joint>'
    )
    path.write_text(ARM.format(extra=links))
    # Visuals are parsed only into a plant with a SceneGraph.
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), DiagramBuilder())
    config = RobotModelConfig(model=str(path), tcp_frame="tool", home_position_rad=(0.0, 0.0))
    with pytest.raises(ValueError) as refused:
        add_robot_model(plant, config)
    message = str(refused.value)
    assert "<literal-string>" not in message
    # Located at the element that holds Drake's line (the link and its joint
    # share one line here).
    assert f"{path} (link 'green'): error: Joint 'green_fix' has unrecognized type" in message


def test_the_z1s_seven_friction_warnings_are_one_sentence(caplog):
    """The issue's case: 7 warnings at <literal-string>.urdf, on every parse."""
    require_robot_data()
    from msea_drake.robots.model import resolve_model_path

    model = "package://example-robot-data/robots/z1_description/urdf/z1.urdf"
    config = RobotModelConfig(
        model=model, tcp_frame="gripperStator", home_position_rad=(0.0, 1.5, -1.0, -0.5, 0.0, 0.0)
    )
    caplog.set_level(logging.WARNING)
    for _ in range(2):
        add_robot_model(MultibodyPlant(0.0), config)
    said = _said(caplog)
    assert said == [
        f"robot.model {str(resolve_model_path(model))!r}: Drake does not model joint friction: "
        "the <dynamics friction> of joints joint1, joint2, joint3, joint4, joint5, joint6, "
        "jointGripper is left out (their <dynamics damping> is simulated)"
    ]


def test_the_element_of_a_line():
    text = "\n".join(
        [
            '<robot name="r">',  # 1
            '  <link name="a"/>',  # 2
            '  <joint name="j" type="fixed">',  # 3
            '    <dynamics friction="1"/>',  # 4
            "  </joint>",  # 5
            "  <!-- <link name='commented'> -->",  # 6
            '  <transmission name="t"><joint name="j"/>',  # 7
            '    <actuator name="m"/>',  # 8
            "  </transmission>",  # 9
            "</robot>",  # 10
        ]
    )
    assert enclosing_element(text, 2) == "link 'a'"
    assert enclosing_element(text, 3) == "joint 'j'"
    assert enclosing_element(text, 4) == "joint 'j'"
    assert enclosing_element(text, 6) is None
    assert enclosing_element(text, 8) == "transmission 't'"
    assert enclosing_element(text, 10) is None
    assert enclosing_element(text, 99) is None


def test_another_threads_drake_messages_pass_through(tmp_path):
    path = tmp_path / "m.urdf"
    path.write_text("<robot/>")
    messages = ParserMessages(path)
    record = logging.LogRecord("drake", logging.WARNING, "", 0, "x.urdf:1: warning: w", (), None)
    with messages:
        record.thread = threading.get_native_id()
        assert messages.filter(record) is False  # this thread's: taken
        record.thread = -1
        assert messages.filter(record) is True  # another thread's: logged as Drake's
