"""ISO/TS 15066 body regions as scenario values.

A scenario names the body region its obstacle stands for in
``obstacle.body_region`` and applies it itself (``ObstacleConfig`` and the
scenario's ``body_region`` options, ``msea_drake.scenes.slider.scenario``).
:func:`body_region_values` spells out the same dotted scenario values, so a
campaign records them as parameter columns (it applies them right after a
draw, which gives the scenario the region would give anyway):

- ``obstacle.bubble.obstacle_mass_kg`` = m_H and
  ``obstacle.bubble.obstacle_stiffness_n_per_m`` = k (the K_m and K_s gains of
  eq. 10) always;
- ``contact.stiffness_N_per_m`` = k if ``contact_stiffness`` (the contact then
  has the region's stiffness instead of Section V's 100 N/m);
- ``msea.safe_energy_J`` = E_SAFE = F_T^2 / (2 k) if ``safe_energy`` (the
  energy the region's spring stores at its transient force limit, ISO/TS
  15066 Annex A).
"""

from msea_drake.core.iso15066 import body_region

#: Scenario key of the region label.
BODY_REGION_KEY = "obstacle.body_region"


def body_region_values(
    name: str, *, contact_stiffness: bool = False, safe_energy: bool = False
) -> dict:
    """The dotted scenario values a body region implies.

    Args:
        name: a key of ``msea_drake.core.iso15066.BODY_REGIONS``.
        contact_stiffness: also set the contact stiffness k_m to the region's k.
        safe_energy: also set E_SAFE = F_T^2 / (2 k).

    Returns:
        ``{"obstacle.body_region": name, "obstacle.bubble.obstacle_mass_kg": ..., ...}``.

    Raises:
        ValueError: for an unknown region.
    """
    region = body_region(name)
    values = {
        BODY_REGION_KEY: region.name,
        "obstacle.bubble.obstacle_mass_kg": region.effective_mass_kg,
        "obstacle.bubble.obstacle_stiffness_n_per_m": region.stiffness_N_per_m,
    }
    if contact_stiffness:
        values["contact.stiffness_N_per_m"] = region.stiffness_N_per_m
    if safe_energy:
        values["msea.safe_energy_J"] = region.safe_energy_J
    return values
