"""People as data: the parts list, its validation, the whole-body person, its runs."""

import math
import re

import numpy as np
import pytest

from msea_drake.core.body_regions import body_region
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
