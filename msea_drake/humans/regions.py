"""The body region of a human part, including regions without a permitted contact.

A part of a person names its ISO/TS 15066 body region by the short names of
the package's one body-region table
(``msea_drake.core.iso15066.BODY_REGION_TABLE``, where every number is
cited): "hand", "forearm", "upper_arm", "chest", "abdomen", "pelvis",
"back_shoulders", and also "skull", "face", "neck", "thigh", "lower_leg".

The last five carry no force limit in that table: ISO/TS 15066 does not permit
transient contact with the skull, the forehead or the face, and the public
quasi-static figures found for them, the neck, the thighs and the lower legs
could not be confirmed against the standard. A part in such a region is
judged "no permissible contact": its transient and quasi-static limits are
0 N, so any contact with it is a violation (:class:`NoContactRegion`). No
limit is invented; the region keeps its k and m_H (Table A.3) for the
two-mass model and the contact law.
"""

import dataclasses
from types import MappingProxyType

from msea_drake.core.iso15066 import BODY_REGION_TABLE, BodyRegion
from msea_drake.core.iso15066 import BODY_REGIONS as _PERMITTED
from msea_drake.core.validation import require_positive

_N_PER_MM = 1e3


@dataclasses.dataclass(frozen=True)
class NoContactRegion(BodyRegion):
    """A body region with no permissible contact: every limit is 0.

    Same attributes as :class:`BodyRegion`; ``quasi_static_force_N``,
    ``transient_force_N`` and ``energy_limit_J`` are 0, so a contact of any
    force exceeds them (peak > 0 N).
    """

    quasi_static_force_N: float = 0.0
    transient_force_N: float = 0.0
    energy_limit_J: float = 0.0

    def __post_init__(self):
        if not self.name or not isinstance(self.name, str):
            raise ValueError(f"name = {self.name!r} is not allowed: it must be a non-empty str")
        require_positive(f"{self.name}.effective_mass_kg", self.effective_mass_kg)
        require_positive(f"{self.name}.stiffness_N_per_m", self.stiffness_N_per_m)
        for name in ("quasi_static_force_N", "transient_force_N", "energy_limit_J"):
            if getattr(self, name) != 0.0:
                raise ValueError(
                    f"{self.name}.{name} = {getattr(self, name)!r} is not allowed: it must be 0 "
                    "(no permissible contact)"
                )

    @property
    def safe_energy_J(self) -> float:
        """0 J: no energy may be transferred to this region."""
        return 0.0


def contact_permitted(region: BodyRegion) -> bool:
    """Whether ISO/TS 15066 (as tabulated here) permits any contact with the region."""
    return not isinstance(region, NoContactRegion)


#: Every region of the table by short name: the permitted ones as
#: ``msea_drake.core.iso15066`` has them, the others as NoContactRegion.
HUMAN_REGIONS = MappingProxyType(
    {
        row.name: _PERMITTED[row.name]
        if row.name in _PERMITTED
        else NoContactRegion(row.name, row.effective_mass_kg, row.stiffness_N_per_mm * _N_PER_MM)
        for row in BODY_REGION_TABLE
    }
)

#: The permitted region whose transient limit calibrates the contact law of a
#: no-contact region (the hand's 280 N: the smallest transient limit of the
#: limbs, i.e. the stiffest calibrated contact c = 4 k^2 / (9 F_T) per k).
CALIBRATION_REGION_FOR_NO_CONTACT = "hand"


def human_region(name: str) -> BodyRegion:
    """The body region of a part, by short name.

    Args:
        name: one of ``HUMAN_REGIONS`` ("hand", "chest", "skull", ...).

    Returns:
        A :class:`BodyRegion` (a :class:`NoContactRegion` for the regions
        without a confirmed limit).

    Raises:
        ValueError: naming ``region`` and the allowed names.
    """
    try:
        return HUMAN_REGIONS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"region = {name!r} is not allowed: it must be one of {tuple(HUMAN_REGIONS)}"
        ) from None


def calibration_force_N(region: BodyRegion) -> float:
    """The force F (N) the region's simulated contact law is calibrated at.

    The scene calibrates a compliant part so that it stores F^2 / (2 k) at
    F (``human_hydroelastic_modulus_Pa``). For a permitted region F is its
    transient limit F_T; a no-contact region has none, so it takes the
    transient limit of ``CALIBRATION_REGION_FOR_NO_CONTACT`` with its own k:
    this shapes the simulated contact only, never a judgement.

    Args:
        region: the part's region.

    Returns:
        F (N), > 0.
    """
    if contact_permitted(region):
        return region.transient_force_limit_N
    return HUMAN_REGIONS[CALIBRATION_REGION_FOR_NO_CONTACT].transient_force_limit_N
