"""A URDF that defines one material name in two colours (example-robot-data's
Kinova): Drake refuses it, the loader renames the second definition."""

import xml.etree.ElementTree as ElementTree

import pytest
from pydrake.geometry import SceneGraph
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from msea_drake.robots.model import _distinct_materials

_URDF = """<robot name="two">
  <link name="a">
    <visual><geometry><box size="0.1 0.1 0.1"/></geometry>
      <material name="paint"><color rgba="1 0 0 1"/></material></visual>
  </link>
  <link name="b">
    <visual><geometry><box size="0.1 0.1 0.1"/></geometry>
      <material name="paint"><color rgba="{second}"/></material></visual>
    <visual><geometry><box size="0.1 0.1 0.1"/></geometry>
      <material name="paint"/></visual>
  </link>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit effort="1" lower="-1" upper="1" velocity="1"/></joint>
</robot>"""


def _parse(text: str) -> None:
    plant = MultibodyPlant(0.001)
    scene_graph = SceneGraph()  # kept alive while the plant registers geometry
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    Parser(plant).AddModelsFromString(text, "urdf")


def test_a_material_redefined_in_another_colour_is_renamed_and_drake_accepts_it():
    text = _URDF.format(second="0 0 1 1")
    with pytest.raises(RuntimeError, match="paint"):
        _parse(text)  # Drake's own refusal, the reason for the rename
    root = ElementTree.fromstring(text)
    assert _distinct_materials(root)
    names = [
        (material.get("name"), material.find("color") is not None)
        for material in root.iter("material")
    ]
    # The first definition keeps its name, the second is renamed, the
    # reference (no colour) is left alone.
    assert names == [("paint", True), ("paint__2", True), ("paint", False)]
    _parse(ElementTree.tostring(root, encoding="unicode"))


def test_the_same_definition_twice_is_left_as_it_is():
    root = ElementTree.fromstring(_URDF.format(second="1 0 0 1"))
    assert not _distinct_materials(root)
    assert [material.get("name") for material in root.iter("material")] == ["paint"] * 3
