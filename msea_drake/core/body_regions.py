"""ISO/TS 15066 body-region figures for power and force limiting (PFL), by short name.

A view of the package's one body-region table
(``msea_drake.core.iso15066.BODY_REGION_TABLE``, where the sources of every
number are cited) under the arm scene's short names: "hand", "forearm",
"upper_arm", "chest", "back_shoulders", "abdomen", "pelvis". Each entry
carries what the transient-contact model of ISO/TS 15066 needs: the effective
mass m_H of the body region (kg), its effective spring constant k (N/m), the
permissible quasi-static and transient contact forces (N, also as
``quasi_static_force_limit_N`` and ``transient_force_limit_N``) and the
permissible transferred energy (J). The model is a two-mass, one-spring
impact: mu = m_H m_R / (m_H + m_R), peak force F = v sqrt(mu k), transferred
energy E = F^2 / (2 k).

``body_region("hand")`` and ``iso15066.body_region("hand_fingers")`` hold the
same numbers; only the name differs. Regions without a confirmed transient
force limit (skull, face, neck, thigh, lower leg) are not here: a preset must
not rest on an unconfirmed number.
"""

from msea_drake.core.iso15066 import BODY_REGIONS_BY_SHORT_NAME, BodyRegion

__all__ = ["BODY_REGIONS", "BodyRegion", "body_region"]

#: The regions, keyed by short name (entries named so).
BODY_REGIONS = BODY_REGIONS_BY_SHORT_NAME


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
