"""The person of a scene, as data: the hand's path, the parts, the hold, the table contact.

Pure Python (numpy, no Drake). :class:`PersonConfig` is the one description
of the person: the arm scenario's YAML ``scene:`` section
(``msea_drake.scenes.arm.world_config.ArmSceneSection``) is a PersonConfig
with the scene's other keys added, so its ``human_*`` keys are these fields;
the world builder (``msea_drake.scenes.arm.world``) and the Meshcat framing
(``msea_drake.scenes.arm.scene_framing``) read the person from it.

:class:`HumanPathConfig` is the hand's periodic path; the parts are
:class:`msea_drake.humans.parts.HumanPart` entries (docs/people.md); with no
parts the person is :data:`DEFAULT_HAND` and :data:`DEFAULT_FOREARM` on the
path (:attr:`PersonConfig.parts`).
"""

import dataclasses
import math

import numpy as np

from msea_drake.core.validation import require_finite, require_in_range, require_vector
from msea_drake.humans.parts import HumanPart, validate_parts, validate_table_contact


@dataclasses.dataclass(frozen=True)
class HumanPathConfig:
    """The hand's periodic path: out, into the workspace, out again.

    p_H(t) = (p_r + p_e) / 2 - (p_e - p_r) / 2 cos(2 pi t / T + phi): at
    t = 0 (phi = 0) the hand is at the retracted point p_r, at T / 2 at the
    extended point p_e (where the TCP passes), with the peak speed
    pi |p_e - p_r| / T halfway. The forearm follows at a fixed offset behind
    the hand along the reach axis (p_e - p_r), which is also the capsules'
    axis.

    Attributes:
        hand_retracted_position_m: p_r (m), world, the hand's centre.
        hand_extended_position_m: p_e (m), world; |p_e - p_r| in
            [0.01, 2] m.
        period_s: T (s), in [0.5, 120].
        phase_rad: phi (rad), finite.
    """

    hand_retracted_position_m: tuple[float, float, float] = (0.95, 0.0, 0.25)
    hand_extended_position_m: tuple[float, float, float] = (0.55, 0.0, 0.25)
    period_s: float = 6.0
    phase_rad: float = 0.0

    def __post_init__(self) -> None:
        retracted = require_vector("hand_retracted_position_m", self.hand_retracted_position_m, 3)
        extended = require_vector("hand_extended_position_m", self.hand_extended_position_m, 3)
        object.__setattr__(self, "hand_retracted_position_m", retracted)
        object.__setattr__(self, "hand_extended_position_m", extended)
        stroke_m = float(np.linalg.norm(np.subtract(extended, retracted)))
        if not 0.01 <= stroke_m <= 2.0:
            raise ValueError(
                f"hand_extended_position_m = {extended!r} is out of range: its distance "
                f"from hand_retracted_position_m = {retracted!r} is {stroke_m!r} m, it "
                "must lie in [0.01, 2] m"
            )
        require_in_range("period_s", self.period_s, 0.5, 120.0)
        require_finite("phase_rad", self.phase_rad)

    @property
    def midpoint_m(self) -> np.ndarray:
        """(p_r + p_e) / 2 (m)."""
        return 0.5 * (np.array(self.hand_retracted_position_m) + self.hand_extended_position_m)

    @property
    def half_stroke_m(self) -> np.ndarray:
        """(p_e - p_r) / 2 (m), the per-axis amplitude."""
        return 0.5 * (np.array(self.hand_extended_position_m) - self.hand_retracted_position_m)

    @property
    def reach_direction(self) -> np.ndarray:
        """Unit vector from p_r to p_e (the forearm-to-fingers axis)."""
        stroke = self.half_stroke_m
        return stroke / np.linalg.norm(stroke)

    @property
    def angular_frequency_rad_per_s(self) -> float:
        """2 pi / T (rad/s)."""
        return 2.0 * math.pi / self.period_s

    def hand_position_m(self, time_s: float) -> np.ndarray:
        """p_H(t) (m), the hand's centre."""
        angle = self.angular_frequency_rad_per_s * time_s + self.phase_rad
        return self.midpoint_m - self.half_stroke_m * math.cos(angle)

    def hand_velocity_m_per_s(self, time_s: float) -> np.ndarray:
        """dp_H/dt (m/s)."""
        omega = self.angular_frequency_rad_per_s
        return self.half_stroke_m * omega * math.sin(omega * time_s + self.phase_rad)


#: The default person's hand: a capsule (radius 3 cm, cylinder 10 cm) on the
#: hand path, its centre the path's point (ISO region "hand").
DEFAULT_HAND = HumanPart("hand", "hand", radius_m=0.03, length_m=0.10, motion="path")
#: The default person's forearm: a capsule (radius 4 cm, cylinder 22 cm) on
#: the hand path; its ``position_m`` is set per path
#: (:attr:`PersonConfig.forearm_offset_m`).
DEFAULT_FOREARM = HumanPart("forearm", "forearm", radius_m=0.04, length_m=0.22, motion="path")


@dataclasses.dataclass(frozen=True)
class PersonConfig:
    """The person: the hand's path, the parts, the soft hold and the table contact.

    The field names are the YAML keys of the arm scenario's ``scene:``
    section (:class:`msea_drake.scenes.arm.world_config.ArmSceneSection`
    derives from this class), so that ``scene.human_path.period_s`` and
    the others keep their names.

    Attributes:
        human_path: the hand's periodic path (:class:`HumanPathConfig`).
        human_hold_stiffness_N_per_m: PD stiffness (N/m) of the soft hold
            that keeps each part on its motion, in [1, 1e5].
        human_parts: the person as a list of parts
            (:class:`msea_drake.humans.parts.HumanPart`, docs/people.md);
            empty (default): :data:`DEFAULT_HAND` and :data:`DEFAULT_FOREARM`
            (:attr:`parts`).
        human_table_contact: false (default): the person does not collide
            with the table (a collision filter). true: it does, so a part may
            lie on it (``HumanPart.rests_on_table``; the clamp case); at build
            time no part may start inside the table, a resting part must touch
            its top, and only robot-person contacts count as the contact force
            on the human and as F_I.
    """

    human_path: HumanPathConfig = HumanPathConfig()
    human_hold_stiffness_N_per_m: float = 1000.0
    human_parts: tuple[HumanPart, ...] = ()
    human_table_contact: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.human_path, HumanPathConfig):
            raise ValueError(
                f"human_path = {self.human_path!r} is not allowed: it must be a HumanPathConfig"
            )
        object.__setattr__(self, "human_parts", validate_parts(self.human_parts))
        validate_table_contact(self.human_parts, self.human_table_contact)
        require_in_range("human_hold_stiffness_N_per_m", self.human_hold_stiffness_N_per_m, 1, 1e5)

    @property
    def parts(self) -> tuple[HumanPart, ...]:
        """The person's parts: ``human_parts``, or the hand and the forearm.

        The default person is two ``path`` parts of gain 1: the hand on the
        path and the forearm at :attr:`forearm_offset_m` behind it, both
        along the reach axis (the scene before parts were data).
        """
        if self.human_parts:
            return self.human_parts
        forearm = dataclasses.replace(DEFAULT_FOREARM, position_m=tuple(self.forearm_offset_m))
        return (DEFAULT_HAND, forearm)

    @property
    def forearm_offset_m(self) -> np.ndarray:
        """The default forearm's centre minus the hand's centre (m): back along the reach axis.

        Capsule end to capsule end the two overlap by about a hand radius at
        the wrist (they do not collide with each other).
        """
        hand, forearm = DEFAULT_HAND, DEFAULT_FOREARM
        distance_m = 0.5 * (hand.length_m + forearm.length_m) + forearm.radius_m
        return -distance_m * self.human_path.reach_direction
