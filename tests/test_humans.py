"""People as data: the parts list, its validation, the whole-body person, its runs."""

import math
import re

import numpy as np
import pytest

from msea_drake.core.iso15066 import body_region
from msea_drake.humans.parts import HumanPart, part_centre_m, total_mass_kg, validate_parts
from msea_drake.humans.regions import (
    HUMAN_REGIONS,
    NoContactRegion,
    calibration_force_N,
    contact_permitted,
    human_region,
)


def test_part_defaults_to_its_regions_effective_mass():
    part = HumanPart("right_hand", "hand", radius_m=0.03, length_m=0.1)
    assert part.effective_mass_kg == body_region("hand").effective_mass_kg == 0.6
    assert HumanPart("chest", "chest", mass_kg=12.5).effective_mass_kg == 12.5


@pytest.mark.parametrize(
    ("values", "key"),
    [
        ({"shape": "cone"}, "shape"),
        ({"region": "elbow"}, "region"),
        ({"mass_kg": 0.0}, "mass_kg"),
        ({"mass_kg": -1.0}, "mass_kg"),
        ({"radius_m": 0.0}, "radius_m"),
        ({"length_m": -0.1}, "length_m"),
        ({"box_size_m": (0.1, 0.0, 0.1)}, "box_size_m[1]"),
        ({"axis": (0.0, 0.0, 0.0)}, "axis"),
        ({"motion": "walk"}, "motion"),
        ({"position_m": (0.0, 1.0)}, "position_m"),
        ({"path_gain": 1.5}, "path_gain"),
        ({"name": "left hand"}, "name"),
    ],
)
def test_bad_part_values_are_refused_naming_the_key(values, key):
    arguments = {"name": "part", "region": "hand", **values}
    with pytest.raises(ValueError, match="^" + re.escape(key) + " = "):
        HumanPart(**arguments)


def test_part_names_must_be_unique():
    parts = [HumanPart("hand", "hand"), HumanPart("hand", "forearm")]
    with pytest.raises(ValueError, match="human_parts = \\['hand'\\]"):
        validate_parts(parts)


def test_regions_without_a_limit_permit_no_contact():
    for name in ("skull", "face", "neck", "thigh", "lower_leg"):
        region = human_region(name)
        assert isinstance(region, NoContactRegion)
        assert not contact_permitted(region)
        # Any contact force exceeds a limit of 0 N.
        assert region.transient_force_limit_N == region.quasi_static_force_limit_N == 0.0
        assert region.safe_energy_J == 0.0
        # Its contact law is calibrated at the hand's F_T, never at 0 N.
        assert calibration_force_N(region) == body_region("hand").transient_force_limit_N
    for name in ("hand", "forearm", "upper_arm", "chest", "abdomen", "pelvis"):
        region = human_region(name)
        assert region is body_region(name)
        assert contact_permitted(region)
        assert calibration_force_N(region) == region.transient_force_limit_N
    assert set(HUMAN_REGIONS) >= {"skull", "neck", "chest", "hand"}


def test_path_part_follows_its_gain_of_the_hand_path():
    extended = (0.5, 0.05, 0.29)
    hand = (0.7, 0.2, 0.29)
    part = HumanPart("forearm", "forearm", motion="path", position_m=(0.1, 0.1, 0.0), path_gain=0.5)
    centre = part_centre_m(part, hand, extended)
    np.testing.assert_allclose(centre, (0.5 + 0.1 + 0.1, 0.05 + 0.1 + 0.075, 0.29))
    fixed = HumanPart("chest", "chest", position_m=(0.9, 0.0, 0.4))
    assert part_centre_m(fixed, hand, extended) == (0.9, 0.0, 0.4)
    assert math.isclose(total_mass_kg([part, fixed]), 2.0 + 40.0)


# --- The whole-body person in the arm scene (Drake) ---------------------------

WHOLE_BODY_PARTS = {
    "right_hand": "hand",
    "right_forearm": "forearm",
    "right_upper_arm": "upper_arm",
    "head": "skull",
    "neck": "neck",
    "chest": "chest",
    "abdomen": "abdomen",
    "pelvis": "pelvis",
    "left_upper_arm": "upper_arm",
    "left_forearm": "forearm",
    "left_hand": "hand",
}


@pytest.fixture(scope="module")
def whole_body():
    from pydrake.systems.framework import DiagramBuilder

    from msea_drake.scenes.arm.diagram import scene_config
    from msea_drake.scenes.arm.scenario import load_arm_scenario
    from msea_drake.scenes.arm.world import add_arm_scene

    scenario = load_arm_scenario("arm_whole_body")
    builder = DiagramBuilder()
    scene = add_arm_scene(builder, scene_config(scenario))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    scene.set_initial_state(context)
    return scenario, scene, diagram, context


def test_whole_body_builds_with_the_regions_masses(whole_body):
    _, scene, _, _ = whole_body
    names = {obstacle.name: obstacle for obstacle in scene.obstacles}
    assert set(names) == {f"human_{name}" for name in WHOLE_BODY_PARTS}
    for name, region in WHOLE_BODY_PARTS.items():
        obstacle = names[f"human_{name}"]
        assert obstacle.body_region is human_region(region)
        assert obstacle.body.default_mass() == human_region(region).effective_mass_kg
    # The head and the neck permit no contact; the trunk is 40 kg per region.
    assert not contact_permitted(names["human_head"].body_region)
    assert names["human_chest"].body.default_mass() == 40.0


def test_every_part_starts_clear_of_the_table_and_the_robot(whole_body):
    _, scene, _, context = whole_body
    plant, scene_graph = scene.plant, scene.scene_graph
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    table_ids = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("table"))
    smallest_m = math.inf
    for obstacle in scene.obstacles:
        for human_id in obstacle.geometry_ids:
            for other in (*table_ids, *scene.robot_geometry_ids):
                gap_m = query.ComputeSignedDistancePairClosestPoints(human_id, other).distance
                smallest_m = min(smallest_m, gap_m)
                assert gap_m > 0.005, (obstacle.name, gap_m)
    assert smallest_m < 0.2  # the reaching hand starts near the robot


def test_whole_body_collision_candidates_are_robot_times_person(whole_body):
    _, scene, _, _ = whole_body
    inspector = scene.scene_graph.model_inspector()
    robot = set(scene.robot_geometry_ids)
    person = {geometry for obstacle in scene.obstacles for geometry in obstacle.geometry_ids}
    candidates = inspector.GetCollisionCandidates()
    assert len(candidates) == len(robot) * len(person) == 14 * 11
    for first, second in candidates:
        assert (first in robot and second in person) or (first in person and second in robot)


def test_default_person_is_the_hand_and_forearm_as_before():
    from msea_drake.core.iso15066 import body_region
    from msea_drake.humans.scene import (
        HumanPathGeometry,
        human_part_urdf_text,
        part_axis,
        part_hydroelastic_modulus_Pa,
        part_reference_m,
    )
    from msea_drake.scenes.arm.world import ArmSceneConfig, human_hydroelastic_modulus_Pa

    config = ArmSceneConfig()
    hand, forearm = config.scene.parts
    path = HumanPathGeometry.of(config.scene.human_path)
    assert (hand.name, hand.region, forearm.name, forearm.region) == (
        "hand",
        "hand",
        "forearm",
        "forearm",
    )
    # Bit for bit the references of the scene before parts were data.
    np.testing.assert_array_equal(part_reference_m(hand, path), path.midpoint_m)
    np.testing.assert_array_equal(
        part_reference_m(forearm, path), path.midpoint_m + config.scene.forearm_offset_m
    )
    # The hand and forearm capsules of the scene before parts were data.
    for part, (region, radius_m) in ((hand, ("hand", 0.03)), (forearm, ("forearm", 0.04))):
        legacy = body_region(region)
        assert part_hydroelastic_modulus_Pa(part, 0.04) == human_hydroelastic_modulus_Pa(
            legacy, radius_m, 0.04
        )
        assert part.effective_mass_kg == legacy.effective_mass_kg
    text = human_part_urdf_text(
        "human_hand", hand, part_axis(hand, path), path.midpoint_m, 1e3, 49.0
    )
    assert '<drake:capsule radius="0.03" length="0.1"/>' in text
    assert '<mass value="0.6"/>' in text


def test_whole_body_parts_are_refused_naming_the_key(tmp_path):
    from msea_drake.config import ScenarioError
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    for part, key in (
        ("{name: a, region: hand, mass_kg: 0.0}", "scene.human_parts[0].mass_kg"),
        ("{name: a, region: elbow}", "scene.human_parts[0].region"),
        ("{name: a, region: hand, shape: cone}", "scene.human_parts[0].shape"),
    ):
        file = tmp_path / "person.yaml"
        file.write_text(f"extends: arm.yaml\nscene:\n  human_parts:\n    - {part}\n")
        with pytest.raises(ScenarioError) as error:
            load_arm_scenario(file)
        assert error.value.key == key


def test_whole_body_closed_loop_judges_each_contact_by_its_region():
    from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm
    from msea_drake.scenes.arm.job import arm_metrics
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    # IC strikes the reaching hand around t = 2.5 s (fully extended).
    scenario = load_arm_scenario("arm_whole_body").with_values({"duration_s": 3.0})
    built = build_arm_diagram(scenario, "IC")
    metrics = arm_metrics(built, simulate_arm(built), scenario.scene.contact_model)
    contacts = metrics["contacts"]
    assert contacts
    touched = {contact["obstacle"] for contact in contacts}
    assert touched & {"human_right_hand", "human_right_forearm"}
    for contact in contacts:
        region = human_region(WHOLE_BODY_PARTS[contact["obstacle"].removeprefix("human_")])
        assert contact["body_region"] == region.name
        assert contact["transient_force_limit_N"] == region.transient_force_limit_N
        assert contact["quasi_static_force_limit_N"] == region.quasi_static_force_limit_N
        assert contact["respects_transient_limit"] == (
            contact["peak_force_N"] <= region.transient_force_limit_N
        )
