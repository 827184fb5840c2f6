"""ISO/TS 15066 body-region figures for power and force limiting (PFL).

One frozen table, :data:`BODY_REGIONS`, and a look-up by name,
:func:`body_region`. Each entry carries what the transient-contact model of
ISO/TS 15066 needs: the effective mass m_H of the body region (kg), its
effective spring constant k (N/m), the permissible quasi-static and transient
contact forces (N) and the permissible transferred energy (J). The model is
a two-mass, one-spring impact: mu = m_H m_R / (m_H + m_R), peak force
F = v sqrt(mu k), transferred energy E = F^2 / (2 k).

Sources (the standard itself is not freely available; these are public
secondary sources, and each value below was found in at least one of them):

- k (N/mm in the standard, stored here in N/m) and m_H: ISO/TS 15066:2016
  Annex A as tabulated in ignc-research/IR-DRL (``collision.py``, "based on
  ISO/TS 15066").
- Quasi-static forces: a public ISO 10218-2:2025 Annex A PFL calculator
  (ISO 10218-2:2025 carries over the ISO/TS 15066 body model); transient
  = 2 x quasi-static, the standard's factor for regions where transient
  contact is allowed.
- Energy limits: JakobThumm/sara-shield's configuration ("from ISO/TS
  15066:2016"). They are close to E = F_T^2 / (2 k) (hand 0.52 J against
  0.49 J, forearm 1.28 J against 1.3 J, chest 1.57 J against 1.6 J).

Regions without a confirmed transient force limit (skull, face, neck, thigh,
lower leg) are left out on purpose: a preset must not rest on an unconfirmed
number.
"""

import dataclasses

from msea_drake.core.validation import require_positive

_N_PER_MM = 1000.0


@dataclasses.dataclass(frozen=True)
class BodyRegion:
    """ISO/TS 15066 PFL figures of one body region.

    Attributes:
        name: Look-up key, lower case with underscores (e.g. ``"hand"``).
        effective_mass_kg: m_H (kg), the body region's effective mass.
        stiffness_N_per_m: k (N/m), its effective spring constant.
        quasi_static_force_limit_N: Permissible quasi-static contact force (N).
        transient_force_limit_N: Permissible transient contact force (N).
        energy_limit_J: Permissible transferred energy (J).
    """

    name: str
    effective_mass_kg: float
    stiffness_N_per_m: float
    quasi_static_force_limit_N: float
    transient_force_limit_N: float
    energy_limit_J: float

    def __post_init__(self) -> None:
        if not self.name or not isinstance(self.name, str):
            raise ValueError(f"name = {self.name!r} is not allowed: it must be a non-empty str")
        require_positive("effective_mass_kg", self.effective_mass_kg)
        require_positive("stiffness_N_per_m", self.stiffness_N_per_m)
        require_positive("quasi_static_force_limit_N", self.quasi_static_force_limit_N)
        require_positive("transient_force_limit_N", self.transient_force_limit_N)
        require_positive("energy_limit_J", self.energy_limit_J)


#: The regions, keyed by name. Energies from sara-shield where it lists them;
#: for back/shoulders, abdomen and pelvis, which it does not, E = F_T^2 / (2 k)
#: (the standard's own relation), rounded to 0.1 J.
BODY_REGIONS: dict[str, BodyRegion] = {
    region.name: region
    for region in (
        BodyRegion("hand", 0.6, 75 * _N_PER_MM, 140.0, 280.0, 0.49),
        BodyRegion("forearm", 2.0, 40 * _N_PER_MM, 160.0, 320.0, 1.3),
        BodyRegion("upper_arm", 3.0, 30 * _N_PER_MM, 150.0, 300.0, 1.5),
        BodyRegion("chest", 40.0, 25 * _N_PER_MM, 140.0, 280.0, 1.6),
        BodyRegion("back_shoulders", 40.0, 35 * _N_PER_MM, 210.0, 420.0, 2.5),
        BodyRegion("abdomen", 40.0, 10 * _N_PER_MM, 110.0, 220.0, 2.4),
        BodyRegion("pelvis", 40.0, 25 * _N_PER_MM, 180.0, 360.0, 2.6),
    )
}


def body_region(name: str) -> BodyRegion:
    """The ISO/TS 15066 figures of a body region.

    Args:
        name: One of ``BODY_REGIONS`` (e.g. ``"hand"``, ``"forearm"``).

    Returns:
        The region's frozen entry.

    Raises:
        ValueError: If the name is unknown (the message lists the known ones).
    """
    try:
        return BODY_REGIONS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"body region = {name!r} is not allowed: it must be one of {tuple(BODY_REGIONS)}"
        ) from None
