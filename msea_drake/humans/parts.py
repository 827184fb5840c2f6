"""A person as data: a list of parts, each a shape, a mass, a body region and a motion.

Pure Python (no Drake): what a scenario's ``scene.human_parts`` holds and
the arithmetic the scene needs (where each part is at time t). The scene
(``msea_drake.scenes.arm.world``) turns each part into its own body.

Each part is one rigid body of its own on x/y/z prismatic joints, held on its
motion by a soft PD, gravity off (the person holds itself up), except a part
that ``rests_on_table``: its weight lies on the table (gravity on), which
holds it against a push from above (a clamp):

- **mass**: default the ISO/TS 15066 region's effective mass m_H (Table A.3),
  the mass of the standard's two-mass transient model, so that a contact
  with the part meets exactly m_H, not the person behind it;
- **region**: a short name of the one body-region table
  (:func:`msea_drake.humans.regions.human_region`); each part is judged
  against its own region's transient and quasi-static limits;
- **shape**: a capsule (radius, cylinder length, axis), a sphere (radius) or
  a box (three edge lengths, its z along the axis);
- **motion**: ``fixed`` (held at ``position_m``, world) or ``path``: it
  follows the scene's periodic hand path p(t) (retracted p_r, extended p_e,
  period, phase), moving ``path_gain`` times the hand's displacement, from
  ``position_m`` relative to the hand when fully extended:
  c(t) = p_e + position_m + g (p(t) - p_e). With g < 1 the parts toward the
  shoulder move less than the hand: an arm that stretches.

Parts only translate, they never rotate, and are not joined to each other:
an articulated arm driven along a joint trajectory would couple the masses
through its joints (a touch on the hand would meet hand + forearm + upper arm
through the elbow's and the shoulder's hold), which is not the standard's
model; translating parts keep m_H exact and the motion C++-only.
"""

import dataclasses
import math

from msea_drake.core.validation import (
    require_choice,
    require_in_range,
    require_vector,
)
from msea_drake.humans.regions import human_region

#: The shapes a part may have.
PART_SHAPES = ("capsule", "sphere", "box")
#: How a part moves.
PART_MOTIONS = ("path", "fixed")


#: Prefix of every part's model instance and body name.
BODY_PREFIX = "human_"


@dataclasses.dataclass(frozen=True)
class HumanPart:
    """One part of a person (see the module docstring).

    Attributes:
        name: unique within the person, letters, digits and "_" (the
            scene's body is ``human_<name>``).
        region: the ISO/TS 15066 body region (short name, e.g. "hand",
            "chest", "skull").
        shape: "capsule", "sphere" or "box".
        radius_m: capsule or sphere radius (m), in [0.005, 0.3].
        length_m: capsule cylinder length (m, without the caps), in [0, 1].
        box_size_m: box edge lengths (m) along its x, y, z, each in
            [0.01, 1] (only for "box").
        axis: the capsule's axis (the box's z) in world; None: the hand
            path's reach direction p_e - p_r for a ``path`` part, world z for
            a ``fixed`` one. Nonzero.
        mass_kg: the part's mass (kg), in (0, 200]; None: the region's
            effective mass m_H.
        motion: "fixed" or "path".
        position_m: "fixed": the centre in world (m). "path": the centre
            relative to the hand path's extended point p_e when extended (m).
        path_gain: g, the fraction of the hand path's displacement the part
            moves ("path" only), in [0, 1].
        rests_on_table: the part lies on the table top: gravity acts on it
            and its weight rests on the table, which holds it when the robot
            presses it down (it cannot recoil). Only for a ``fixed`` part;
            the scene needs ``human_table_contact`` and checks at build time
            that ``position_m`` puts the part's lowest point on the table top
            (then the hold's set-point is the resting pose, and the hold
            carries none of the weight).
    """

    name: str
    region: str
    shape: str = "capsule"
    radius_m: float = 0.05
    length_m: float = 0.0
    box_size_m: tuple[float, float, float] = (0.1, 0.1, 0.1)
    axis: tuple[float, float, float] | None = None
    mass_kg: float | None = None
    motion: str = "fixed"
    position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    path_gain: float = 1.0
    rests_on_table: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or not _is_identifier(self.name):
            raise ValueError(
                f"name = {self.name!r} is not allowed: it must be a non-empty word of letters, "
                "digits and '_'"
            )
        human_region(self.region)
        require_choice("shape", self.shape, PART_SHAPES)
        require_in_range("radius_m", self.radius_m, 0.005, 0.3)
        require_in_range("length_m", self.length_m, 0.0, 1.0)
        size = require_vector("box_size_m", self.box_size_m, 3)
        for index, value in enumerate(size):
            require_in_range(f"box_size_m[{index}]", value, 0.01, 1.0)
        object.__setattr__(self, "box_size_m", size)
        if self.axis is not None:
            axis = require_vector("axis", self.axis, 3)
            if math.hypot(*axis) < 1e-9:
                raise ValueError(f"axis = {axis!r} is not allowed: it must be a nonzero vector")
            object.__setattr__(self, "axis", axis)
        if self.mass_kg is not None:
            require_in_range("mass_kg", self.mass_kg, 0.0, 200.0, low_inclusive=False)
        require_choice("motion", self.motion, PART_MOTIONS)
        object.__setattr__(self, "position_m", require_vector("position_m", self.position_m, 3))
        require_in_range("path_gain", self.path_gain, 0.0, 1.0)
        if not isinstance(self.rests_on_table, bool):
            raise ValueError(
                f"rests_on_table = {self.rests_on_table!r} is not allowed: it must be true or false"
            )
        if self.rests_on_table and self.motion != "fixed":
            raise ValueError(
                f"rests_on_table = True is not allowed with motion = {self.motion!r}: only a "
                "'fixed' part can lie on the table"
            )

    @property
    def body_region(self):
        """The part's :class:`~msea_drake.core.iso15066.BodyRegion`."""
        return human_region(self.region)

    @property
    def effective_mass_kg(self) -> float:
        """The simulated mass (kg): ``mass_kg``, or the region's m_H."""
        if self.mass_kg is None:
            return self.body_region.effective_mass_kg
        return float(self.mass_kg)

    def bounding_radius_m(self) -> float:
        """The radius (m) of a sphere about the centre that holds the shape."""
        if self.shape == "box":
            return 0.5 * math.sqrt(sum(edge * edge for edge in self.box_size_m))
        if self.shape == "sphere":
            return self.radius_m
        return self.radius_m + 0.5 * self.length_m


def _is_identifier(text: str) -> bool:
    return all(char.isalnum() or char == "_" for char in text) and text.isascii()


def validate_parts(parts) -> tuple[HumanPart, ...]:
    """Checks a person's parts together.

    Args:
        parts: a sequence of :class:`HumanPart`.

    Returns:
        The parts as a tuple.

    Raises:
        ValueError: naming ``human_parts`` for an empty list or a repeated
            name.
    """
    parts = tuple(parts)
    if not all(isinstance(part, HumanPart) for part in parts):
        raise ValueError(f"human_parts = {parts!r} is not allowed: it must hold HumanPart entries")
    names = [part.name for part in parts]
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise ValueError(
            f"human_parts = {repeated!r} is not allowed: each part name must be unique"
        )
    return parts


def validate_table_contact(parts, human_table_contact) -> None:
    """Checks that resting parts rest on a table they touch.

    Args:
        parts: the person's :class:`HumanPart` entries.
        human_table_contact: the scene's ``human_table_contact`` flag.

    Raises:
        ValueError: naming ``human_table_contact`` when it is not a bool, or
            ``human_parts[i].rests_on_table`` when the flag is false.
    """
    if not isinstance(human_table_contact, bool):
        raise ValueError(
            f"human_table_contact = {human_table_contact!r} is not allowed: it must be "
            "true or false"
        )
    for index, part in enumerate(parts):
        if part.rests_on_table and not human_table_contact:
            raise ValueError(
                f"human_parts[{index}].rests_on_table = True is not allowed with "
                "human_table_contact = false: a part can only rest on a table it touches"
            )


def path_part_reference_m(part: HumanPart, midpoint_m, extended_m) -> tuple[float, ...]:
    """A ``path`` part's centre (m) when the hand is at the path's midpoint.

    c = p_e + position + g (p_mid - p_e); for g = 1 computed as
    p_mid + position (the same float operations as the hand and forearm
    scene had before parts were data).

    Args:
        part: a part with ``motion = "path"``.
        midpoint_m: (p_r + p_e) / 2 (m).
        extended_m: p_e (m).

    Returns:
        The centre (m), world.
    """
    if part.path_gain == 1.0:
        return tuple(m + p for m, p in zip(midpoint_m, part.position_m, strict=True))
    gain = part.path_gain
    return tuple(
        e + p + gain * (m - e)
        for m, e, p in zip(midpoint_m, extended_m, part.position_m, strict=True)
    )


def part_centre_m(part: HumanPart, hand_position_m, extended_m) -> tuple[float, ...]:
    """A part's centre (m) when the hand path is at ``hand_position_m``.

    Args:
        part: the part.
        hand_position_m: p(t) (m), the hand path's point.
        extended_m: p_e (m).

    Returns:
        c (m), world: ``position_m`` for a fixed part,
        p_e + position_m + g (p(t) - p_e) for a path part.
    """
    if part.motion == "fixed":
        return part.position_m
    gain = part.path_gain
    return tuple(
        e + p + gain * (h - e)
        for h, e, p in zip(hand_position_m, extended_m, part.position_m, strict=True)
    )


def total_mass_kg(parts) -> float:
    """The summed simulated mass (kg) of the parts."""
    return float(sum(part.effective_mass_kg for part in parts))
